// exotune_link_test_client: a console process for the link's integration tests and bench,
// driven line by line on stdin; one answer line per request on stdout.
//
//   exotune_link_test_client --domain N (--pki DIR | --no-security) [--identity console]
//       [--observer] [--best-effort] [--cert FILE --key FILE] [--receive-priority N]
// --receive-priority N: Cyclone's receive thread (it delivers the telemetry) and timed-
// event thread at SCHED_FIFO N when permitted (LinkOptions::dds_thread_fifo_priority).
// For the link bench (app/link/README.md "Measured").
// Prints "READY console_id=..." once the client runs, or "ERROR what" and exits 3.
//
// Requests (DEV = device id, MS = milliseconds):
//   wait-alive DEV MS        -> ok waited_ms=.. | fail ...
//   wait-lost DEV MS         -> ok waited_ms=.. reason=.. | fail ...
//   wait-state DEV STATE MS  -> ok | fail state=..
//   status DEV               -> status alive=.. state=.. loa=.. loa_target=.. version=..
//                               console_present=.. ramp_frozen=.. participant=.. accepted=..
//   devices                  -> devices ID:state:alive ...
//   send DEV KIND [key=value ...]     KIND: start stop estop clear loa participant params
//        keys: rid= timeout= target= rate= code= mass= based_on=(N|current)
//              schema= <param.name>=value (overrides on the device's applied set)
//              drop=<param.name>  extra=<name>  (malformed sets for the tests)
//                           -> ack rid=.. result=.. reason=.. dup=.. version=.. rtt_ms=.. text=..
//                            | outcome STATUS rid=.. detail=..
//   flood DEV N              -> flood sent=N accepted=.. rejected=.. reasons=name:count,...
//   telemetry DEV SECONDS    -> telemetry received=.. lost=.. p50_us=.. p99_us=.. max_us=..
//   estop-bench DEV N LOGFILE -> estop n=.. p50_ms=.. p99_ms=.. ack_p99_ms=..
//                               (LOGFILE: the daemon's --estop-log; e-stop sent -> frame)
//   ack-bench DEV N          -> ackbench n=.. p50_ms=.. p99_ms=..
//   late-acks                -> late n=..
//   sleep MS | quit
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exotune/link/client.hpp>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace exotune;
using link::CommandKind;
using ms = std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(
      v.size() - 1, static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1));
  return v[i];
}

std::map<std::string, std::string> KeyValues(std::istringstream& in) {
  std::map<std::string, std::string> kv;
  std::string tok;
  while (in >> tok) {
    const auto eq = tok.find('=');
    if (eq == std::string::npos)
      kv[tok] = "";
    else
      kv[tok.substr(0, eq)] = tok.substr(eq + 1);
  }
  return kv;
}

std::string Quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) o += (c == '"' ? '\'' : c);
  return o + "\"";
}

void PrintOutcome(const link::Outcome& o, std::uint64_t rid) {
  if (o.status == link::Outcome::Status::kAcked) {
    std::printf(
        "ack rid=%llu result=%s reason=%s dup=%d version=%llu loa_target=%g rate=%g "
        "rtt_ms=%.3f text=%s\n",
        static_cast<unsigned long long>(o.ack.request_id),
        std::string(link::ToString(o.ack.result)).c_str(),
        std::string(link::ToString(o.ack.reason)).c_str(), o.ack.duplicate ? 1 : 0,
        static_cast<unsigned long long>(o.ack.params_version), o.ack.loa_target,
        o.ack.loa_rate_per_s, o.rtt_ms, Quote(o.ack.text).c_str());
  } else {
    std::printf("outcome %s rid=%llu detail=%s\n", std::string(link::ToString(o.status)).c_str(),
                static_cast<unsigned long long>(rid), Quote(o.detail).c_str());
  }
}

bool BuildCommand(link::LinkClient& client, const std::string& dev, const std::string& kind,
                  std::map<std::string, std::string> kv, link::Command* c, std::string* err) {
  c->device_id = dev;
  if (kv.count("rid")) c->request_id = std::stoull(kv["rid"]);
  if (kind == "start")
    c->kind = CommandKind::kStart;
  else if (kind == "stop")
    c->kind = CommandKind::kStop;
  else if (kind == "estop")
    c->kind = CommandKind::kEstop;
  else if (kind == "clear")
    c->kind = CommandKind::kClearFault;
  else if (kind == "loa") {
    c->kind = CommandKind::kSetLoa;
    c->loa_target = std::stod(kv.count("target") ? kv["target"] : "0");
    c->loa_rate_per_s = std::stod(kv.count("rate") ? kv["rate"] : "0.1");
  } else if (kind == "participant") {
    c->kind = CommandKind::kSetParticipant;
    c->participant_code = kv["code"];
    c->body_mass_kg = std::stod(kv.count("mass") ? kv["mass"] : "70");
  } else if (kind == "params") {
    c->kind = CommandKind::kSetParams;
    const auto d = client.Device(dev);
    if (!d || !d->have_params) {
      *err = "no applied parameters seen for " + dev;
      return false;
    }
    c->values = d->params.values;
    c->based_on_version = d->params.version;
    if (kv.count("based_on") && kv["based_on"] != "current")
      c->based_on_version = std::stoull(kv["based_on"]);
    c->schema_hash = controller::kSchemaHash;
    if (kv.count("schema")) c->schema_hash = std::stoull(kv["schema"], nullptr, 0);
    for (const auto& [k, v] : kv) {
      if (k == "drop") {
        std::erase_if(c->values, [&](const link::NamedValue& nv) { return nv.name == v; });
      } else if (k == "extra") {
        c->values.push_back({v, 1.0});
      } else if (k.find('.') != std::string::npos) {
        bool found = false;
        for (auto& nv : c->values)
          if (nv.name == k) {
            nv.value = std::stod(v);
            found = true;
          }
        if (!found) c->values.push_back({k, std::stod(v)});
      }
    }
  } else {
    *err = "unknown kind " + kind;
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = -1;
  std::string pki, identity = "console", cert, key;
  bool no_security = false, observer = false, best_effort = false;
  int receive_priority = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto val = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (k == "--domain")
      domain = std::stoi(val());
    else if (k == "--pki")
      pki = val();
    else if (k == "--identity")
      identity = val();
    else if (k == "--no-security")
      no_security = true;
    else if (k == "--observer")
      observer = true;
    else if (k == "--cert")
      cert = val();
    else if (k == "--key")
      key = val();
    else if (k == "--best-effort")
      best_effort = true;
    else if (k == "--receive-priority")
      receive_priority = std::stoi(val());
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (domain < 0 || (!no_security && pki.empty())) {
    std::fprintf(stderr,
                 "usage: exotune_link_test_client --domain N (--pki DIR | --no-security) "
                 "[--identity NAME] [--observer] [--best-effort] [--receive-priority N]\n");
    return 2;
  }
  link::ClientOptions co;
  co.link.domain_id = static_cast<std::uint32_t>(domain);
  if (!no_security) {
    co.link.security = link::SecurityFiles::FromPkiDir(pki, identity);
    if (!cert.empty()) co.link.security->identity_certificate = cert;
    if (!key.empty()) co.link.security->private_key = key;
  }
  co.link.telemetry_reliable = !best_effort;
  if (receive_priority > 0) co.link.dds_thread_fifo_priority = receive_priority;
  co.role = observer ? link::ClientRole::kObserver : link::ClientRole::kConsole;
  std::unique_ptr<link::LinkClient> client;
  try {
    client = std::make_unique<link::LinkClient>(co);
  } catch (const std::exception& e) {
    std::printf("ERROR %s\n", e.what());
    std::fflush(stdout);
    return 3;
  }
  // Telemetry latency (same host: both clocks are CLOCK_MONOTONIC).
  std::mutex lat_mu;
  std::vector<double> latencies;
  bool collecting = false;
  client->SetTelemetryCallback(
      [&](const std::string&, const link::TelemetrySample& s, std::uint64_t t_rx) {
        std::lock_guard lock(lat_mu);
        if (collecting) latencies.push_back(static_cast<double>(t_rx - s.t_sample_us));
      });
  std::printf("READY console_id=%s\n", client->console_id().c_str());
  std::fflush(stdout);

  std::string line;
  while (std::getline(std::cin, line)) {
    std::istringstream in(line);
    std::string op, dev;
    in >> op;
    if (op.empty()) continue;
    if (op == "quit") break;
    if (op == "sleep") {
      int n = 0;
      in >> n;
      std::this_thread::sleep_for(ms(n));
      std::printf("ok\n");
    } else if (op == "wait-alive" || op == "wait-lost") {
      int n = 0;
      in >> dev >> n;
      const bool want = op == "wait-alive";
      const auto t0 = Clock::now();
      const bool ok = client->WaitFor(
          dev, [&](const link::DeviceInfo& d) { return d.alive == want; }, ms(n));
      const double waited = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      const auto d = client->Device(dev);
      std::printf("%s waited_ms=%.1f reason=%s\n", ok ? "ok" : "fail", waited,
                  Quote(d ? d->lost_reason : "unknown").c_str());
    } else if (op == "wait-state") {
      std::string state;
      int n = 0;
      in >> dev >> state >> n;
      const bool ok = client->WaitFor(
          dev,
          [&](const link::DeviceInfo& d) {
            return d.alive && link::ToString(d.status.state) == state;
          },
          ms(n));
      const auto d = client->Device(dev);
      std::printf("%s state=%s\n", ok ? "ok" : "fail",
                  d ? std::string(link::ToString(d->status.state)).c_str() : "none");
    } else if (op == "status") {
      in >> dev;
      const auto d = client->Device(dev);
      if (!d) {
        std::printf("status none\n");
      } else {
        const auto& s = d->status;
        std::printf(
            "status alive=%d state=%s fault=%u loa=%.4f loa_target=%.4f version=%llu "
            "params_version=%llu console_present=%d ramp_frozen=%d participant=%s "
            "mass=%g accepted=%llu rejected=%llu last_rid=%llu ticks=%llu overruns=%llu\n",
            d->alive ? 1 : 0, std::string(link::ToString(s.state)).c_str(),
            static_cast<unsigned>(s.fault), s.loa, s.loa_target,
            static_cast<unsigned long long>(s.params_version),
            static_cast<unsigned long long>(d->have_params ? d->params.version : 0),
            s.console_present ? 1 : 0, s.ramp_frozen ? 1 : 0,
            s.participant_code.empty() ? "-" : s.participant_code.str().c_str(), s.body_mass_kg,
            static_cast<unsigned long long>(s.commands_accepted),
            static_cast<unsigned long long>(s.commands_rejected),
            static_cast<unsigned long long>(s.last_request_id),
            static_cast<unsigned long long>(s.ticks), static_cast<unsigned long long>(s.overruns));
      }
    } else if (op == "devices") {
      std::printf("devices");
      for (const auto& d : client->Devices())
        std::printf(" %s:%s:%d", d.device_id.c_str(),
                    std::string(link::ToString(d.status.state)).c_str(), d.alive ? 1 : 0);
      std::printf("\n");
    } else if (op == "send") {
      std::string kind;
      in >> dev >> kind;
      auto kv = KeyValues(in);
      link::Command c;
      std::string err;
      if (!BuildCommand(*client, dev, kind, kv, &c, &err)) {
        std::printf("error %s\n", Quote(err).c_str());
      } else {
        if (c.request_id == 0) c.request_id = client->NextRequestId();
        const int timeout = kv.count("timeout") ? std::stoi(kv["timeout"]) : 1000;
        PrintOutcome(client->SendAndWait(c, ms(timeout)), c.request_id);
      }
    } else if (op == "flood") {
      int n = 0;
      in >> dev >> n;
      int accepted = 0, rejected = 0, other = 0;
      std::map<std::string, int> reasons;
      for (int i = 0; i < n; ++i) {
        link::Command c;
        c.device_id = dev;
        c.kind = CommandKind::kSetLoa;
        c.loa_target = 0.0;
        c.loa_rate_per_s = 0.1;
        const auto o = client->SendAndWait(c, ms(1000));
        if (o.status != link::Outcome::Status::kAcked) {
          ++other;
          continue;
        }
        (o.ack.accepted() ? accepted : rejected)++;
        ++reasons[std::string(link::ToString(o.ack.reason))];
      }
      std::printf("flood sent=%d accepted=%d rejected=%d unanswered=%d reasons=", n, accepted,
                  rejected, other);
      for (const auto& [r, k] : reasons) std::printf("%s:%d,", r.c_str(), k);
      std::printf("\n");
    } else if (op == "telemetry") {
      double seconds = 0;
      in >> dev >> seconds;
      const link::TelemetryRing* ring = nullptr;
      const auto wait_until = Clock::now() + ms(5000);
      while ((ring = client->Telemetry(dev)) == nullptr && Clock::now() < wait_until)
        std::this_thread::sleep_for(ms(10));
      if (ring == nullptr) {
        std::printf("telemetry none\n");
        std::fflush(stdout);
        continue;
      }
      {
        std::lock_guard lock(lat_mu);
        latencies.clear();
        collecting = true;
      }
      const auto s0 = ring->stats();
      std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
      const auto s1 = ring->stats();
      std::vector<double> lat;
      {
        std::lock_guard lock(lat_mu);
        collecting = false;
        lat.swap(latencies);
      }
      const auto sent = s1.last_seq - s0.last_seq;
      const auto received = s1.received - s0.received;
      std::printf(
          "telemetry sent=%llu received=%llu lost=%llu p50_us=%.1f p99_us=%.1f "
          "max_us=%.1f\n",
          static_cast<unsigned long long>(sent), static_cast<unsigned long long>(received),
          static_cast<unsigned long long>(s1.lost - s0.lost), Percentile(lat, 0.5),
          Percentile(lat, 0.99), lat.empty() ? NAN : *std::max_element(lat.begin(), lat.end()));
    } else if (op == "ack-bench") {
      int n = 0;
      in >> dev >> n;
      std::vector<double> rtt;
      for (int i = 0; i < n; ++i) {
        const auto o = client->SetLoa(dev, 0.0, 0.1);
        if (o.status == link::Outcome::Status::kAcked) rtt.push_back(o.rtt_ms);
      }
      std::printf("ackbench n=%zu p50_ms=%.3f p99_ms=%.3f\n", rtt.size(), Percentile(rtt, 0.5),
                  Percentile(rtt, 0.99));
    } else if (op == "estop-bench") {
      int n = 0;
      std::string log;
      in >> dev >> n >> log;
      std::vector<double> lat, acks;
      // The daemon's --estop-log: one JSON object a line, "t_us" the frame's time.
      auto lines = [&] {
        std::ifstream f(log);
        std::vector<unsigned long long> v;
        for (std::string l; std::getline(f, l);) {
          const auto k = l.find("\"t_us\":");
          if (k != std::string::npos) v.push_back(std::stoull(l.substr(k + 7)));
        }
        return v;
      };
      for (int i = 0; i < n; ++i) {
        // Each e-stop while assisting: clear, wait until the status says idle (the link
        // judges a start against the last published state), start, and wait until the
        // level is rising.
        client->ClearFault(dev);
        client->WaitFor(
            dev,
            [](const link::DeviceInfo& d) { return d.status.state == link::DeviceState::kIdle; },
            ms(2000));
        client->Start(dev);
        client->SetLoa(dev, 0.5, 1.0);
        client->WaitFor(
            dev,
            [](const link::DeviceInfo& d) {
              return d.status.state == link::DeviceState::kAssisting && d.status.loa > 0.0;
            },
            ms(2000));
        const std::size_t before = lines().size();
        link::Command c;
        c.device_id = dev;
        c.kind = CommandKind::kEstop;
        const auto o = client->SendAndWait(c, ms(1000));
        if (o.status == link::Outcome::Status::kAcked) acks.push_back(o.rtt_ms);
        const auto until = Clock::now() + ms(1000);
        while (Clock::now() < until) {
          const auto v = lines();
          if (v.size() > before) {
            lat.push_back(static_cast<double>(v.back() - o.ack.t_sent_us) / 1000.0);
            break;
          }
          std::this_thread::sleep_for(ms(2));
        }
      }
      std::printf("estop n=%zu p50_ms=%.3f p99_ms=%.3f ack_p99_ms=%.3f\n", lat.size(),
                  Percentile(lat, 0.5), Percentile(lat, 0.99), Percentile(acks, 0.99));
    } else if (op == "late-acks") {
      std::printf("late n=%zu\n", client->TakeLateAcks().size());
    } else {
      std::printf("error unknown request %s\n", Quote(op).c_str());
    }
    std::fflush(stdout);
  }
  return 0;
}
