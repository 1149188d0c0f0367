#include "storage_record_store.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exotune/storage/export.hpp>
#include <filesystem>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <variant>

#ifndef EXOTUNE_VERSION
#define EXOTUNE_VERSION "unknown"
#endif

namespace exotune::console {

namespace st = exotune::storage;
namespace fs = std::filesystem;

namespace {

// Generic events keep the console kind in front of the text: "[session] Session ended".
std::string Tagged(const std::string& kind, const std::string& text) {
  return "[" + kind + "] " + text;
}

}  // namespace

std::unique_ptr<StorageRecordStore> StorageRecordStore::Open(const std::string& path,
                                                             StorageStoreOptions options) {
  st::Store s = st::Store::Open(path, options.open);
  return std::unique_ptr<StorageRecordStore>(
      new StorageRecordStore(std::move(s), std::move(options)));
}

StorageRecordStore::StorageRecordStore(st::Store store, StorageStoreOptions options)
    : store_(std::move(store)), opt_(std::move(options)) {
  export_dir_ = !opt_.export_dir.empty()
                    ? opt_.export_dir
                    : (fs::path(store_.path()).parent_path() / "exports").string();
  if (opt_.software_version.empty()) opt_.software_version = EXOTUNE_VERSION;
  anchor_wall_us_ = store_.NowUs();
}

StorageRecordStore::~StorageRecordStore() = default;  // each SessionWriter flushes

std::string StorageRecordStore::Describe() const { return "SQLite database " + store_.path(); }

std::int64_t StorageRecordStore::WallUs(double t_s) const {
  return anchor_wall_us_ + static_cast<std::int64_t>(std::llround((t_s - anchor_t_s_) * 1e6));
}

double StorageRecordStore::ConsoleS(std::int64_t wall_us) const {
  return anchor_t_s_ + static_cast<double>(wall_us - anchor_wall_us_) * 1e-6;
}

// [SECTION] Participants and profiles

std::vector<ParticipantRecord> StorageRecordStore::Participants() {
  std::vector<ParticipantRecord> out;
  for (const auto& p : store_.ListParticipants())
    out.push_back({p.code, p.body_mass_kg, p.height_m.value_or(0.0)});
  return out;
}

void StorageRecordStore::CreateParticipant(const ParticipantRecord& p) {
  st::NewParticipant n;
  n.code = p.code;
  n.body_mass_kg = p.body_mass_kg;
  if (p.height_m > 0.0) n.height_m = p.height_m;
  store_.AddParticipant(n);  // "cannot add participant 'P01': the code is already in use"
}

std::vector<VersionRecord> StorageRecordStore::Versions(const std::string& code) {
  std::vector<VersionRecord> out;
  for (const auto& m : store_.ListProfiles(code)) {
    VersionRecord r;
    r.version = m.version;
    r.parent = m.parent_version.value_or(0);
    r.t_s = ConsoleS(m.created_us);
    r.author = m.author;
    r.note = m.feedback_note;
    r.active = m.active;
    r.params = store_.LoadProfile(code, m.version).params;
    out.push_back(std::move(r));
  }
  latest_seen_[code] = out.empty() ? 0 : out.back().version;
  return out;
}

int StorageRecordStore::SaveVersion(const std::string& code, const VersionRecord& v) {
  auto seen = latest_seen_.find(code);
  // First save of this participant in this run without a Versions() read: base it on
  // what the file holds now.
  const int base =
      seen != latest_seen_.end() ? seen->second : store_.LatestVersion(code).value_or(0);
  st::SaveProfileRequest r;
  r.participant_code = code;
  r.params = v.params;
  if (base > 0) r.based_on_version = base;
  r.author = v.author.empty() ? opt_.author : v.author;
  r.feedback_note = v.note;
  r.source =
      v.parent > 0 && v.parent != base ? "console:from-v" + std::to_string(v.parent) : "console";
  r.make_active = true;
  try {
    const st::ProfileMeta m = store_.SaveProfile(r);
    latest_seen_[code] = m.version;
    return m.version;
  } catch (const st::ConflictError& e) {
    // Reported once; the next save builds on the newer version (nothing is overwritten:
    // versions are immutable).
    latest_seen_[code] = e.latest_version();
    throw;
  }
}

// [SECTION] Sessions and events

int StorageRecordStore::StartSession(const std::string& code, double t_s,
                                     const SessionStart& start) {
  anchor_wall_us_ = store_.NowUs();
  anchor_t_s_ = t_s;
  st::NewSession n;
  n.participant_code = code;
  n.kind = start.kind == SessionKind::kRefinement ? st::SessionKind::kRefinement
                                                  : st::SessionKind::kAcclimation;
  n.device_id = start.device_id;
  n.software_version = opt_.software_version;
  n.profile_version = store_.GetParticipant(code).active_version;
  n.started_us = anchor_wall_us_;
  const st::Session s = store_.StartSession(n);
  const int id = static_cast<int>(s.id);
  writers_[id] = std::make_unique<st::SessionWriter>(&store_, s.id, 250.0);
  return id;
}

st::SessionWriter& StorageRecordStore::Writer(int session) {
  auto it = writers_.find(session);
  if (it != writers_.end()) return *it->second;
  // A session of an earlier run (or another console): check that it exists first.
  store_.GetSession(session);
  return *(writers_[session] = std::make_unique<st::SessionWriter>(&store_, session, 250.0));
}

void StorageRecordStore::EndSession(int session, double t_s) {
  if (auto it = writers_.find(session); it != writers_.end()) {
    const bool flushed = it->second->Flush();
    const std::string why = it->second->status().last_error;
    if (!flushed) {
      // Keep the writer (and its queue) for a later attempt; the session stays open.
      throw std::runtime_error("session " + std::to_string(session) +
                               " not ended: events still waiting to be written (" + why + ")");
    }
    writers_.erase(it);
  }
  store_.EndSession(session, WallUs(t_s));
}

st::EventData StorageRecordStore::ToStorage(const EventRecord& e) {
  const auto& d = e.detail;
  if (e.kind == "loa" && d.loa) {
    st::LoaChange x;
    x.requested_target = x.target = d.loa->target;
    x.requested_rate_per_s = x.rate_per_s = d.loa->rate_per_s;
    return x;
  }
  if ((e.kind == "apply" || e.kind == "revert") && d.apply) {
    st::ParamApply x;
    x.request_id = static_cast<std::uint32_t>(d.apply->request_id);
    if (d.apply->version > 0) x.profile_version = d.apply->version;
    for (const auto& c : d.apply->changes) x.changes.push_back({c.name, c.old_value, c.new_value});
    return x;
  }
  if (e.kind == "ack" && d.ack) {
    st::ParamAck x;
    x.request_id = static_cast<std::uint32_t>(d.ack->request_id);
    x.result = d.ack->result == EventDetail::AckResult::kAccepted   ? st::AckResult::kAccepted
               : d.ack->result == EventDetail::AckResult::kRejected ? st::AckResult::kRejected
                                                                    : st::AckResult::kTimeout;
    x.reason = d.ack->reason;
    x.latency_s = d.ack->latency_s;
    return x;
  }
  if (e.kind == "feedback") return st::FeedbackNote{e.text, d.profile_version};
  if (e.kind == "fault" && d.fault) {
    if (d.fault->cleared) return st::FaultCleared{d.fault->code, "device"};
    return st::FaultEvent{d.fault->code, e.text, true};
  }
  if (e.kind == "estop" && d.estop) {
    return st::Estop{*d.estop == EventDetail::EstopSource::kDevice ? st::EstopSource::kDevice
                                                                   : st::EstopSource::kConsole};
  }
  return st::OperatorNote{Tagged(e.kind, e.text)};
}

EventRecord StorageRecordStore::FromStorage(const st::EventData& data) {
  EventRecord r;
  r.text = st::Describe(data);
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, st::LoaChange>) {
          r.kind = "loa";
          r.detail.loa = EventDetail::Loa{x.requested_target, x.requested_rate_per_s};
        } else if constexpr (std::is_same_v<T, st::ParamApply>) {
          r.kind = "apply";
          EventDetail::Apply a;
          a.request_id = x.request_id;
          a.version = x.profile_version.value_or(0);
          for (const auto& c : x.changes) a.changes.push_back({c.name, c.old_value, c.new_value});
          r.detail.apply = std::move(a);
        } else if constexpr (std::is_same_v<T, st::ParamAck>) {
          r.kind = "ack";
          r.detail.ack = EventDetail::Ack{
              x.request_id,
              x.result == st::AckResult::kAccepted   ? EventDetail::AckResult::kAccepted
              : x.result == st::AckResult::kRejected ? EventDetail::AckResult::kRejected
                                                     : EventDetail::AckResult::kTimeout,
              x.reason, x.latency_s};
        } else if constexpr (std::is_same_v<T, st::FeedbackNote>) {
          r.kind = "feedback";
          r.text = x.text;
          r.detail.profile_version = x.profile_version;
        } else if constexpr (std::is_same_v<T, st::FaultEvent>) {
          r.kind = "fault";
          r.text = x.text;
          r.detail.fault = EventDetail::Fault{x.code, false};
        } else if constexpr (std::is_same_v<T, st::FaultCleared>) {
          r.kind = "fault";
          r.detail.fault = EventDetail::Fault{x.code, true};
        } else if constexpr (std::is_same_v<T, st::Estop>) {
          r.kind = "estop";
          r.detail.estop = x.source == st::EstopSource::kConsole
                               ? EventDetail::EstopSource::kConsole
                               : EventDetail::EstopSource::kDevice;
        } else if constexpr (std::is_same_v<T, st::OperatorNote>) {
          // "[kind] text" from ToStorage; a note from elsewhere (exotune db) is a "note".
          r.kind = "note";
          r.text = x.text;
          if (x.text.size() > 2 && x.text[0] == '[') {
            if (const auto close = x.text.find("] "); close != std::string::npos) {
              r.kind = x.text.substr(1, close - 1);
              r.text = x.text.substr(close + 2);
            }
          }
        } else {  // connection lost / restored
          r.kind = "device";
        }
      },
      data);
  return r;
}

void StorageRecordStore::AddEvent(int session, const EventRecord& e) {
  auto& w = Writer(session);
  if (!w.Log(st::Event{WallUs(e.t_s), ToStorage(e)})) {
    const auto& s = w.status();
    throw std::runtime_error(std::to_string(s.pending_events) +
                             " event(s) waiting to be written: " + s.last_error);
  }
}

void StorageRecordStore::AddTelemetry(int session, const std::vector<ui::TelemetrySample>& samples,
                                      controller::Fault fault) {
  if (samples.empty()) return;
  auto& w = Writer(session);
  using C = ui::Channel;
  for (const auto& u : samples) {
    st::TelemetrySample s;
    s.t_us = WallUs(u.t_s);
    for (std::size_t i = 0; i < 2; ++i) {
      const bool l = i == 0;
      auto& d = s.side[i];
      d.hip_rad = u[l ? C::kHipLeft : C::kHipRight];
      d.hip_vel_rad_s = u[l ? C::kVelLeft : C::kVelRight];
      d.tau_cmd_Nm = u[l ? C::kTauCmdLeft : C::kTauCmdRight];
      d.tau_meas_Nm = u[l ? C::kTauMeasLeft : C::kTauMeasRight];
      d.power_W = u[l ? C::kPowLeft : C::kPowRight];
      d.alpha = u[l ? C::kAlphaLeft : C::kAlphaRight];
    }
    s.beta = u[C::kBeta];
    s.loa = u[C::kLoa];
    s.fault = static_cast<std::uint16_t>(fault);
    s.heel_strike = static_cast<std::uint8_t>((u.heel_strike[0] ? st::kHeelStrikeLeft : 0) |
                                              (u.heel_strike[1] ? st::kHeelStrikeRight : 0));
    w.Record(s);
  }
}

std::vector<SessionRecord> StorageRecordStore::Sessions(const std::string& code) {
  std::vector<SessionRecord> out;
  auto list = store_.ListSessions(code);
  std::sort(list.begin(), list.end(), [](const auto& a, const auto& b) { return a.id > b.id; });
  for (const auto& s : list) {
    const std::time_t t = static_cast<std::time_t>(s.started_us / 1000000);
    std::tm tm{};
    localtime_r(&t, &tm);
    char when[32];
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M", &tm);
    char b[160];
    std::snprintf(b, sizeof b, "#%lld  %s  %s  %d events%s", static_cast<long long>(s.id), when,
                  std::string(st::ToString(s.kind)).c_str(), s.event_count,
                  s.ended_us ? "" : "  (open)");
    out.push_back({static_cast<int>(s.id), b, ConsoleS(s.started_us)});
  }
  return out;
}

std::vector<EventRecord> StorageRecordStore::Events(int session) {
  if (auto it = writers_.find(session); it != writers_.end()) it->second->Flush();
  std::vector<EventRecord> out;
  for (const auto& se : store_.ListEvents(session)) {
    EventRecord r = FromStorage(se.event.data);
    r.t_s = ConsoleS(se.event.t_us);
    out.push_back(std::move(r));
  }
  return out;
}

ExportResult StorageRecordStore::ExportSession(int session) {
  if (auto it = writers_.find(session); it != writers_.end()) it->second->Flush();
  std::error_code ec;
  fs::create_directories(export_dir_, ec);
  if (ec) {
    throw std::runtime_error("cannot create the export folder " + export_dir_ + ": " +
                             ec.message());
  }
  const st::SessionExport x = st::ExportSessionCsv(store_, session, export_dir_);
  return {export_dir_, {x.session_csv, x.events_csv, x.telemetry_csv}, x.events, x.samples};
}

}  // namespace exotune::console
