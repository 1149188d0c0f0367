// Event kinds <-> JSON text, and their one-line descriptions.
#include <cstdio>
#include <exotune/storage/error.hpp>
#include <exotune/storage/events.hpp>
#include <nlohmann/json.hpp>

namespace exotune::storage {
namespace {

using nlohmann::json;

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

template <class T>
T Get(const json& j, const char* key, T fallback) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return fallback;
  return it->get<T>();
}

std::optional<int> GetOptInt(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return std::nullopt;
  return it->get<int>();
}

json OptToJson(const std::optional<int>& v) { return v ? json(*v) : json(nullptr); }

}  // namespace

std::string_view ToString(AckResult r) {
  switch (r) {
    case AckResult::kAccepted:
      return "accepted";
    case AckResult::kRejected:
      return "rejected";
    case AckResult::kTimeout:
      return "timeout";
  }
  return "unknown";
}

std::string_view ToString(EstopSource s) {
  switch (s) {
    case EstopSource::kConsole:
      return "console";
    case EstopSource::kDevice:
      return "device";
    case EstopSource::kButton:
      return "button";
  }
  return "unknown";
}

std::string_view KindName(const EventData& e) {
  return std::visit(
      Overloaded{
          [](const LoaChange&) { return std::string_view("loa_change"); },
          [](const ParamApply&) { return std::string_view("param_apply"); },
          [](const ParamAck&) { return std::string_view("param_ack"); },
          [](const FeedbackNote&) { return std::string_view("feedback"); },
          [](const FaultEvent&) { return std::string_view("fault"); },
          [](const FaultCleared&) { return std::string_view("fault_cleared"); },
          [](const Estop&) { return std::string_view("estop"); },
          [](const ConnectionLost&) { return std::string_view("connection_lost"); },
          [](const ConnectionRestored&) { return std::string_view("connection_restored"); },
          [](const OperatorNote&) { return std::string_view("note"); },
      },
      e);
}

FaultEvent MakeFaultEvent(controller::Fault f) {
  FaultEvent e;
  e.code = static_cast<std::uint16_t>(f);
  e.text = std::string(controller::ToString(f));
  e.latched = controller::IsLatching(f);
  return e;
}

std::string Describe(const EventData& e) {
  return std::visit(
      Overloaded{
          [](const LoaChange& x) {
            std::string s =
                "LoA target " + Fmt("%.2f", x.target) + " at " + Fmt("%.3f", x.rate_per_s) + "/s";
            if (x.refused) return "LoA request " + Fmt("%.2f", x.requested_target) + " refused";
            if (x.clamped) {
              s += " (asked " + Fmt("%.2f", x.requested_target) + " at " +
                   Fmt("%.3f", x.requested_rate_per_s) + "/s, clamped)";
            }
            return s;
          },
          [](const ParamApply& x) {
            std::string s = "apply #" + std::to_string(x.request_id);
            if (x.profile_version) s += " of profile v" + std::to_string(*x.profile_version);
            s += ": " + std::to_string(x.changes.size()) + " change(s)";
            for (std::size_t i = 0; i < x.changes.size() && i < 4; ++i) {
              const auto& c = x.changes[i];
              s += (i ? ", " : " ") + c.name + " " + Fmt("%g", c.old_value) + " -> " +
                   Fmt("%g", c.new_value);
            }
            if (x.changes.size() > 4) s += ", ...";
            return s;
          },
          [](const ParamAck& x) {
            std::string s =
                "apply #" + std::to_string(x.request_id) + " " + std::string(ToString(x.result));
            if (!x.reason.empty()) s += ": " + x.reason;
            s += " (" + Fmt("%.0f", x.latency_s * 1000.0) + " ms)";
            return s;
          },
          [](const FeedbackNote& x) { return "feedback: " + x.text; },
          [](const FaultEvent& x) {
            return "fault " + std::to_string(x.code) + ": " + x.text +
                   (x.latched ? " (latched)" : "");
          },
          [](const FaultCleared& x) {
            return "fault " + std::to_string(x.code) + " cleared" +
                   (x.by.empty() ? "" : " by " + x.by);
          },
          [](const Estop& x) { return "emergency stop from " + std::string(ToString(x.source)); },
          [](const ConnectionLost& x) { return "connection to " + x.peer + " lost"; },
          [](const ConnectionRestored& x) {
            return "connection to " + x.peer + " restored after " + Fmt("%.1f", x.outage_s) + " s";
          },
          [](const OperatorNote& x) { return "note: " + x.text; },
      },
      e);
}

std::string EventDataToJson(const EventData& e) {
  const json j = std::visit(
      Overloaded{
          [](const LoaChange& x) {
            return json{{"requested_target", x.requested_target},
                        {"requested_rate_per_s", x.requested_rate_per_s},
                        {"target", x.target},
                        {"rate_per_s", x.rate_per_s},
                        {"clamped", x.clamped},
                        {"refused", x.refused}};
          },
          [](const ParamApply& x) {
            json changes = json::array();
            for (const auto& c : x.changes) {
              changes.push_back({{"name", c.name}, {"old", c.old_value}, {"new", c.new_value}});
            }
            return json{{"request_id", x.request_id},
                        {"profile_version", OptToJson(x.profile_version)},
                        {"changes", changes}};
          },
          [](const ParamAck& x) {
            return json{{"request_id", x.request_id},
                        {"result", std::string(ToString(x.result))},
                        {"reason_code", x.reason_code},
                        {"reason", x.reason},
                        {"latency_s", x.latency_s}};
          },
          [](const FeedbackNote& x) {
            return json{{"text", x.text}, {"profile_version", OptToJson(x.profile_version)}};
          },
          [](const FaultEvent& x) {
            return json{{"code", x.code}, {"text", x.text}, {"latched", x.latched}};
          },
          [](const FaultCleared& x) {
            return json{{"code", x.code}, {"by", x.by}};
          },
          [](const Estop& x) {
            return json{{"source", std::string(ToString(x.source))}};
          },
          [](const ConnectionLost& x) {
            return json{{"peer", x.peer}};
          },
          [](const ConnectionRestored& x) {
            return json{{"peer", x.peer}, {"outage_s", x.outage_s}};
          },
          [](const OperatorNote& x) {
            return json{{"text", x.text}};
          },
      },
      e);
  return j.dump();
}

EventData EventDataFromJson(std::string_view kind, std::string_view text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& ex) {
    throw StorageError(ErrorKind::kInvalid,
                       "event '" + std::string(kind) + "' has malformed data: " + ex.what());
  }
  if (!j.is_object()) {
    throw StorageError(ErrorKind::kInvalid,
                       "event '" + std::string(kind) + "' data is not an object");
  }
  try {
    if (kind == "loa_change") {
      LoaChange x;
      x.requested_target = Get(j, "requested_target", 0.0);
      x.requested_rate_per_s = Get(j, "requested_rate_per_s", 0.0);
      x.target = Get(j, "target", 0.0);
      x.rate_per_s = Get(j, "rate_per_s", 0.0);
      x.clamped = Get(j, "clamped", false);
      x.refused = Get(j, "refused", false);
      return x;
    }
    if (kind == "param_apply") {
      ParamApply x;
      x.request_id = Get<std::uint32_t>(j, "request_id", 0);
      x.profile_version = GetOptInt(j, "profile_version");
      if (j.contains("changes")) {
        for (const auto& c : j["changes"]) {
          x.changes.push_back(
              {Get<std::string>(c, "name", ""), Get(c, "old", 0.0), Get(c, "new", 0.0)});
        }
      }
      return x;
    }
    if (kind == "param_ack") {
      ParamAck x;
      x.request_id = Get<std::uint32_t>(j, "request_id", 0);
      const auto r = Get<std::string>(j, "result", "accepted");
      x.result = r == "rejected"  ? AckResult::kRejected
                 : r == "timeout" ? AckResult::kTimeout
                                  : AckResult::kAccepted;
      x.reason_code = Get(j, "reason_code", 0);
      x.reason = Get<std::string>(j, "reason", "");
      x.latency_s = Get(j, "latency_s", 0.0);
      return x;
    }
    if (kind == "feedback") {
      return FeedbackNote{Get<std::string>(j, "text", ""), GetOptInt(j, "profile_version")};
    }
    if (kind == "fault") {
      return FaultEvent{Get<std::uint16_t>(j, "code", 0), Get<std::string>(j, "text", ""),
                        Get(j, "latched", true)};
    }
    if (kind == "fault_cleared") {
      return FaultCleared{Get<std::uint16_t>(j, "code", 0), Get<std::string>(j, "by", "")};
    }
    if (kind == "estop") {
      const auto s = Get<std::string>(j, "source", "console");
      return Estop{s == "device"   ? EstopSource::kDevice
                   : s == "button" ? EstopSource::kButton
                                   : EstopSource::kConsole};
    }
    if (kind == "connection_lost") return ConnectionLost{Get<std::string>(j, "peer", "")};
    if (kind == "connection_restored") {
      return ConnectionRestored{Get<std::string>(j, "peer", ""), Get(j, "outage_s", 0.0)};
    }
    if (kind == "note") return OperatorNote{Get<std::string>(j, "text", "")};
  } catch (const json::exception& ex) {
    throw StorageError(ErrorKind::kInvalid,
                       "event '" + std::string(kind) + "' has malformed data: " + ex.what());
  }
  throw StorageError(ErrorKind::kInvalid, "unknown event kind '" + std::string(kind) + "'");
}

}  // namespace exotune::storage
