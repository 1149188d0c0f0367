// The daemon's command line (issue 4; app/controller/README.md): builds the devices
// (simulated or real), the runtime and its loop thread, handles SIGINT/SIGTERM (ramp to
// zero, exit motor mode, exit 0), and writes the loop statistics at exit.
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exotune/io/param_file.hpp>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "cli_util.hpp"
#include "firmware_profile_file.hpp"
#include "tools.hpp"

#ifdef EXOTUNE_HAVE_RUNTIME
#include "exotune/device/can_bus.hpp"
#include "exotune/device/serial_port.hpp"
#include "runtime/device_runtime.hpp"
#include "runtime/estop_probe.hpp"
#include "runtime/faults.hpp"
#include "runtime/recorder.hpp"
#include "runtime/rt_loop.hpp"
#include "runtime/sim_exo.hpp"
#endif
#ifdef EXOTUNE_HAVE_LINK
#include "link/runtime_link.hpp"
#endif

namespace exotune::controller_cli {

#ifdef EXOTUNE_HAVE_RUNTIME
namespace {

using namespace exotune::runtime;

std::string StatusLine(const RuntimeStatus& s) {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "state=%s fault=%u (%s) loa=%.3f target=%.3f params_v=%llu motors=%s/%s "
                "temp=%.1f/%.1fC calibration=%.*s",
                std::string(ToString(s.state)).c_str(), unsigned(s.fault),
                std::string(controller::ToString(s.fault)).c_str(), s.loa, s.loa_target,
                static_cast<unsigned long long>(s.params_version),
                std::string(device::ToString(s.motor[0].state)).c_str(),
                std::string(device::ToString(s.motor[1].state)).c_str(), s.motor[0].temperature_C,
                s.motor[1].temperature_C, int(s.calibration_text.size()),
                s.calibration_text.data());
  return buf;
}

// --events: machine-readable lines on stdout for whoever started the daemon (tests,
// scripts), from the status the main thread sees every 10 ms:
//   READY device_id=ID state=S        once, when the start-up is over (S: ready, or what
//                                     it became, e.g. fault); the link serves by then
//   CONSOLE_LOST loa=X state=S        the controlling console is gone: level held
//   CONSOLE_BACK loa=X held_min=A held_max=B state=S
//                                     it is back; X the level of the last status while
//                                     lost, A and B the lowest and highest of them all
class DaemonEvents {
 public:
  explicit DaemonEvents(std::string device_id)
      : device_id_(device_id.empty() ? "-" : std::move(device_id)) {}
  void Update(const RuntimeStatus& s) {
    const std::string state(ToString(s.state));
    if (!ready_ && s.state != RunState::kUnconfigured && s.state != RunState::kStarting) {
      ready_ = true;
      std::printf("READY device_id=%s state=%s\n", device_id_.c_str(), state.c_str());
    }
    if (s.console_lost && !lost_) {
      lost_ = true;
      min_ = max_ = s.loa;
      std::printf("CONSOLE_LOST loa=%.6f state=%s\n", s.loa, state.c_str());
    } else if (s.console_lost) {
      min_ = std::min(min_, s.loa);
      max_ = std::max(max_, s.loa);
    } else if (lost_) {
      lost_ = false;
      std::printf("CONSOLE_BACK loa=%.6f held_min=%.6f held_max=%.6f state=%s\n", held_, min_, max_,
                  state.c_str());
    }
    if (s.console_lost) held_ = s.loa;
    std::fflush(stdout);
  }

 private:
  std::string device_id_;
  bool ready_ = false, lost_ = false;
  double min_ = 0.0, max_ = 0.0, held_ = 0.0;
};

// --commands: one command a line on stdin, for the lab bench and scripts without a
// console: start | stop | estop | clear | loa X [RATE] | params FILE | calibrate [S] |
// freeze 0|1 | inject KIND [TARGET] [DURATION] [CODE] (simulator) | status | quit
void CommandReader(DeviceRuntime* rt, SimExoskeleton* sim, std::atomic<bool>* quit) {
  std::string line;
  while (!quit->load() && std::getline(std::cin, line)) {
    std::istringstream in(line);
    std::string cmd;
    if (!(in >> cmd)) continue;
    CommandResult r;
    bool show = true;
    if (cmd == "start") {
      r = rt->Start();
    } else if (cmd == "stop") {
      r = rt->Stop();
    } else if (cmd == "estop") {
      rt->EStop();
      r = {true, Reason::kOk, "e-stop sent"};
    } else if (cmd == "clear") {
      r = rt->ClearFault();
    } else if (cmd == "loa") {
      double x = -1, rate = 1.0;
      in >> x >> rate;
      r = rt->SetLoa(x, rate);
    } else if (cmd == "params") {
      // A whole parameter file, based on the version in use (as the console's apply).
      std::string path;
      in >> path;
      try {
        r = rt->SetParams(io::ReadParamFile(path).params, rt->status().params_version);
      } catch (const std::exception& e) {
        std::printf("error: %s\n", e.what());
        show = false;
      }
    } else if (cmd == "calibrate") {
      double d = 0.0;
      in >> d;
      r = rt->Calibrate(d);
    } else if (cmd == "freeze") {
      int f = 1;
      in >> f;
      rt->FreezeRamp(f != 0);
      r = {true, Reason::kOk, f ? "ramp frozen (console lost)" : "ramp resumed"};
    } else if (cmd == "inject" && sim) {
      std::vector<std::string> w;
      for (std::string s; in >> s;) w.push_back(s);
      try {
        if (w.size() == 1 && w[0] == "nan_torque") {
          rt->InjectNonFiniteOutput();  // the law's torque as NaN at the next tick
        } else {
          sim->Inject(ParseFaultSpec(0.0, w));
        }
        r = {true, Reason::kOk, "injected"};
      } catch (const std::exception& e) {
        std::printf("error: %s\n", e.what());
        show = false;
      }
    } else if (cmd == "status") {
      std::printf("%s\n", StatusLine(rt->status()).c_str());
      show = false;
    } else if (cmd == "quit") {
      rt->RequestShutdown();
      show = false;
    } else {
      std::printf("error: unknown command '%s'\n", cmd.c_str());
      show = false;
    }
    if (show) {
      std::printf("%s: %s (reason %u: %.*s)%s\n", cmd.c_str(), r.accepted ? "accepted" : "refused",
                  unsigned(r.reason), int(r.text.size()), r.text.data(),
                  r.clamped ? " [clamped]" : "");
    }
    std::fflush(stdout);
  }
}

}  // namespace
#endif

int RunDaemon(int argc, char** argv) {
  CLI::App app{"exotune-controller: the exoskeleton's control-loop daemon.", "exotune-controller"};
  app.set_help_flag("--help-daemon", "the daemon's options");
  bool sim = false, start = false, commands = false;
  std::string scenario, can, imu_left, imu_right, imu_torso, stats_json, record, params_file;
  std::string profile_name = "ak80-9", participant = "unset", normative;
  double rate_hz = 250.0, duration_s = 0.0, mass_kg = 70.0, loa = 0.0, status_every = 0.0;
  int imu_baud = 921600, cpu = -1;
  app.add_flag("--sim", sim, "run the simulated exoskeleton");
  app.add_option("--scenario", scenario, "scenario file for --sim (default: the built-in demo)");
  app.add_option("--normative", normative, "normative data folder for --sim");
  app.add_option("--can", can, "SocketCAN interface of the AK80-9s");
  app.add_option("--imu-left", imu_left, "serial device of the left thigh IMU");
  app.add_option("--imu-right", imu_right, "serial device of the right thigh IMU");
  app.add_option("--imu-torso", imu_torso, "serial device of the torso IMU");
  app.add_option("--imu-baud", imu_baud, "IMU serial baud rate");
  app.add_option("--rate", rate_hz, "loop rate [Hz]")
      ->check(kFinite)
      ->check(CLI::Range(1.0, 1000.0));
  app.add_option("--duration", duration_s, "run this long [s], then exit cleanly")->check(kFinite);
  app.add_option("--stats-json", stats_json, "write loop statistics here at exit");
  app.add_option("--record-inputs", record,
                 "record the law's inputs (replay log format), and its parameter sets in "
                 "FILE.params.jsonl");
  app.add_option("--params", params_file,
                 "parameter file (default: assets/profiles/default.json, the Phase-1 design; "
                 "'table' for the parameter table's defaults)");
  app.add_option("--mass", mass_kg, "participant body mass [kg]")->check(kFinite);
  app.add_option("--participant", participant, "participant code");
  std::string profile_file;
  auto* profile_opt = app.add_option("--profile", profile_name, "AK80-9 firmware profile");
  app.add_option("--firmware-profile", profile_file,
                 "AK80-9 firmware profile from a JSON file (device/README.md)")
      ->excludes(profile_opt);
  app.add_flag("--start", start, "start assisting as soon as ready");
  app.add_option("--loa", loa, "level of assistance asked for with --start (or kept for Start)")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("--commands", commands, "read commands from stdin (see README)");
  app.add_option("--status-every", status_every, "print a status line every S seconds")
      ->check(kFinite);
  app.add_option("--cpu", cpu, "pin the loop thread to this CPU");
  int nap_us = 0;
  app.add_option("--nap-us", nap_us,
                 "sleep toward each deadline in steps of at most this long [us] (0: one sleep)")
      ->check(CLI::Range(0, 100000));
  double overrun_fault_ms = 20.0;
  app.add_option("--overrun-fault-ms", overrun_fault_ms,
                 "a tick this late latches the overrun fault [ms] (default 20)")
      ->check(kFinite)
      ->check(CLI::Range(4.0, 2000.0));
  double reply_timeout_ms = 20.0;
  app.add_option("--reply-timeout-ms", reply_timeout_ms,
                 "a motor silent this long latches fault 41 [ms] (default 20)")
      ->check(kFinite)
      ->check(CLI::Range(4.0, 200.0));
  double loa_max = 1.0;
  app.add_option("--loa-max", loa_max, "the device's ceiling on the level of assistance (0-1)")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 1.0));
  std::string estop_log;
  app.add_option("--estop-log", estop_log,
                 "append the time of each e-stop's zero-torque CAN frame here (JSON lines)");
  bool events = false;
  app.add_flag("--events", events,
               "print READY, CONSOLE_LOST and CONSOLE_BACK lines on stdout (see README)");
  std::string device_id, pki, command_log;
  unsigned domain = 0;
  bool telemetry_best_effort = false;
  int telemetry_batch = 1;
  double command_rate = 20.0;
#ifdef EXOTUNE_HAVE_LINK
  app.add_option("--device-id", device_id, "serve the console link (DDS) as this device id");
  app.add_option("--domain", domain, "DDS domain of the link (0-230)");
  app.add_option("--pki", pki, "DDS Security files (app/link/make-dev-pki.sh layout, 'device')");
  app.add_option("--command-log", command_log,
                 "append every command's answer here, one JSON object per line (audit trail)");
  app.add_flag("--telemetry-best-effort", telemetry_best_effort,
               "publish telemetry best-effort instead of reliable (for the link bench)");
  app.add_option("--telemetry-batch", telemetry_batch,
                 "flush telemetry every N samples (Cyclone write batching; 1: off)")
      ->check(CLI::Range(1, 250));
  app.add_option("--command-rate-limit", command_rate,
                 "commands per second and console beyond a burst of 20 (default 20)")
      ->check(kFinite)
      ->check(CLI::Range(0.1, 100000.0));
#endif
  if (argc <= 1) {
    std::fputs(app.help().c_str(), stderr);
    return 2;
  }
  if (const int rc = ParseOrExit(app, argc, argv); rc >= 0) return rc;
#ifndef EXOTUNE_HAVE_RUNTIME
  std::fprintf(stderr, "exotune-controller: built without the device layer\n");
  return 1;
#else
  const bool hw = !can.empty() || !imu_left.empty() || !imu_right.empty() || !imu_torso.empty();
  if (sim == hw) {
    std::fprintf(stderr,
                 "exotune-controller: give either --sim or --can IFACE --imu-left DEV "
                 "--imu-right DEV --imu-torso DEV\n");
    return 2;
  }
  if (hw && (can.empty() || imu_left.empty() || imu_right.empty() || imu_torso.empty())) {
    std::fprintf(stderr,
                 "exotune-controller: hardware needs --can, --imu-left, --imu-right and "
                 "--imu-torso\n");
    return 2;
  }
  if (!scenario.empty() && !sim) {
    std::fprintf(stderr, "exotune-controller: --scenario needs --sim\n");
    return 2;
  }
  if (!(duration_s >= 0.0) || !std::isfinite(duration_s)) {
    std::fprintf(stderr,
                 "exotune-controller: --duration %g: must be a finite number of seconds >= 0 "
                 "(0: until stopped)\n",
                 duration_s);
    return 2;
  }
  std::unique_ptr<LoadedProfile> loaded_profile;  // outlives everything that uses it
  const device::ak80::FirmwareProfile* profile = nullptr;
  if (!profile_file.empty()) {
    std::string why;
    loaded_profile = LoadFirmwareProfile(profile_file, &why);
    if (!loaded_profile) {
      std::fprintf(stderr, "exotune-controller: --firmware-profile %s\n", why.c_str());
      return 2;
    }
    profile = &loaded_profile->profile;
  } else {
    profile = device::ak80::FindProfile(profile_name);
    if (!profile) {
      std::fprintf(stderr, "exotune-controller: unknown --profile '%s'\n", profile_name.c_str());
      return 2;
    }
  }

  RuntimeConfig cfg;
  cfg.rate_hz = rate_hz;
  cfg.profile = profile;
  cfg.body_mass_kg = mass_kg;
  cfg.participant_code = participant;
  cfg.autostart = start;
  cfg.autostart_loa = loa;
  cfg.overrun_fault_s = overrun_fault_ms * 1e-3;
  cfg.reply_timeout_s = reply_timeout_ms * 1e-3;
  cfg.loa_max = loa_max;
  // The device starts from the designed profile (issue 3), unless told otherwise.
  if (params_file.empty())
    params_file = std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json";
  if (params_file != "table") {
    try {
      cfg.params = io::ReadParamFile(params_file).params;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "exotune-controller: %s\n", e.what());
      return 2;
    }
  }
  // The GX5s stream at the loop rate: Configure() reads each one's IMU and filter base
  // rates (Get Base Rate) and derives the decimations, or names the rate that does not fit.
  cfg.gx5.sample_rate_hz = rate_hz;

  // Signals: blocked in every thread; the main thread takes them with sigtimedwait.
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);

  std::unique_ptr<SimExoskeleton> world;
  std::unique_ptr<device::SocketCanBus> can_bus;
  std::array<std::unique_ptr<device::PosixSerialPort>, 3> ports;
  DeviceSet devices;
  try {
    if (sim) {
      if (normative.empty()) normative = std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";
      Scenario sc = scenario.empty() ? Scenario::FromText(Scenario::DefaultText(), normative,
                                                          "built-in scenario")
                                     : Scenario::FromFile(scenario, normative);
      SimExoConfig sc_cfg;
      sc_cfg.imu_rate_hz = rate_hz;
      world = std::make_unique<SimExoskeleton>(std::move(sc), *profile, sc_cfg);
      devices = world->devices();
    } else {
      can_bus = std::make_unique<device::SocketCanBus>(can, device::SocketCanBus::Options{});
      const std::string* paths[3] = {&imu_left, &imu_right, &imu_torso};
      for (std::size_t i = 0; i < 3; ++i)
        ports[i] = std::make_unique<device::PosixSerialPort>(*paths[i], imu_baud);
      devices = {can_bus.get(), {ports[0].get(), ports[1].get(), ports[2].get()}, nullptr};
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune-controller: %s\n", e.what());
    return 2;
  }

  // --estop-log: the probe sits between the runtime and the motors' bus.
  std::unique_ptr<EstopFrameProbe> estop_probe;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> estop_file(nullptr, &std::fclose);
  if (!estop_log.empty()) {
    estop_file.reset(std::fopen(estop_log.c_str(), "a"));
    if (!estop_file) {
      std::fprintf(stderr, "exotune-controller: --estop-log %s: %s\n", estop_log.c_str(),
                   std::strerror(errno));
      return 2;
    }
    estop_probe = std::make_unique<EstopFrameProbe>(devices.can, *profile, cfg.motor_ids);
    devices.can = estop_probe.get();
  }
  auto write_estop_frames = [&] {
    for (EstopFrameProbe::Frame f; estop_probe && estop_probe->Take(&f);) {
      std::fprintf(estop_file.get(),
                   "{\"event\":\"estop_zero_torque_frame\",\"t_us\":%llu,\"motor\":%d,"
                   "\"estop\":%u}\n",
                   static_cast<unsigned long long>(f.t_us), f.motor_id, unsigned(f.estop));
      std::fflush(estop_file.get());
    }
  };
  DeviceRuntime rt(cfg, devices);
  if (estop_probe) estop_probe->Attach(&rt);
  rt.Configure();  // throws with the device's name; main() reports it (exit 1)
  std::unique_ptr<InputRecorder> recorder;
  if (!record.empty()) {
    recorder = std::make_unique<InputRecorder>(record, rate_hz);
    rt.SetRecordQueue(&recorder->queue(), &recorder->params_queue());
    recorder->Start();
  }
  RtLoopOptions lo;
  lo.rate_hz = rate_hz;
  lo.duration_s = duration_s;
  lo.cpu = cpu;
  lo.nap_us = nap_us;
#ifdef EXOTUNE_HAVE_LINK
  // The link: commands through RuntimeLinkSink, telemetry and status through the bridge
  // thread (which then is the telemetry queue's only consumer).
  // The audit file outlives the server (whose threads write to it until they stop).
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> audit(nullptr, &std::fclose);
  std::mutex audit_mu;
  if (!command_log.empty()) {
    audit.reset(std::fopen(command_log.c_str(), "a"));
    if (!audit) {
      std::fprintf(stderr, "exotune-controller: --command-log %s: %s\n", command_log.c_str(),
                   std::strerror(errno));
      return 2;
    }
  }
  std::unique_ptr<RuntimeLinkSink> sink;
  std::unique_ptr<link::LinkServer> server;
  std::unique_ptr<TelemetryBridge> bridge;
  if (!device_id.empty()) {
    link::ServerOptions so;
    so.link.domain_id = domain;
    if (!pki.empty()) so.link.security = link::SecurityFiles::FromPkiDir(pki, "device");
    so.device_id = device_id;
    so.initial_params = cfg.params;
    so.initial_params_version = cfg.params_version;
    so.loa_max = cfg.loa_max;
    so.link.telemetry_reliable = !telemetry_best_effort;
    so.telemetry_batch = telemetry_batch;
    so.rate_limit_per_s = command_rate;
    if (audit) {
      so.on_ack = [&audit, &audit_mu](const link::Ack& a) {
        nlohmann::ordered_json j;
        j["t_device_us"] = a.t_device_us;
        j["console"] = a.console_id;
        j["request_id"] = a.request_id;
        j["kind"] = link::ToString(a.kind);
        j["result"] = link::ToString(a.result);
        j["reason"] = static_cast<unsigned>(a.reason);
        j["text"] = a.text;
        j["duplicate"] = a.duplicate;
        j["params_version"] = a.params_version;
        j["loa_target"] = a.loa_target;
        j["loa_rate_per_s"] = a.loa_rate_per_s;
        const std::string line = j.dump() + "\n";
        std::lock_guard lock(audit_mu);
        std::fputs(line.c_str(), audit.get());
        std::fflush(audit.get());
      };
    }
    sink = std::make_unique<RuntimeLinkSink>(&rt);
    server = std::make_unique<link::LinkServer>(so, *sink);
    bridge = std::make_unique<TelemetryBridge>(
        &rt, server.get(), std::string(profile->name) + (sim ? " (simulated)" : ""));
  }
  const bool drain_here = !bridge;
#else
  (void)domain;
  (void)telemetry_best_effort;
  (void)telemetry_batch;
  (void)command_rate;
  const bool drain_here = true;
#endif
  RtLoop loop(&rt, lo);
  loop.Start();
  std::atomic<bool> quit{false};
  std::thread reader;
  if (commands) {
    reader = std::thread(CommandReader, &rt, world.get(), &quit);
    reader.detach();  // blocked in getline; ends with the process
  }

  auto last_status = std::chrono::steady_clock::now();
  bool signalled = false;
  TelemetryRecord sink_rec;
  auto can_state = device::CanControllerState::kActive;
  DaemonEvents said(device_id);
  while (loop.running()) {
    // 10 ms when lines are promised to someone waiting for them (--events, --estop-log).
    timespec wait{0, events || estop_probe ? 10'000'000 : 50'000'000};
    const int sig = sigtimedwait(&sigs, nullptr, &wait);
    if (sig == SIGINT || sig == SIGTERM) {
      if (!signalled)
        std::fprintf(stderr, "exotune-controller: %s: ramping to zero, leaving motor mode\n",
                     sig == SIGINT ? "SIGINT" : "SIGTERM");
      signalled = true;
      rt.RequestShutdown();
    }
    // Without a link the telemetry is drained here (the link's tx thread does it there).
    while (drain_here && rt.telemetry().TryPop(&sink_rec)) {
    }
    const RuntimeStatus now = rt.status();
    if (events) said.Update(now);
    write_estop_frames();
    // Error-passive CAN: a warning at once (a fault latches if it lasts, README "Faults").
    if (const auto cs = now.can_state; cs != can_state) {
      if (cs == device::CanControllerState::kPassive)
        std::fprintf(stderr,
                     "exotune-controller: warning: the CAN controller is error-passive (check "
                     "termination, bitrate, that the motors are powered); fault %u latches "
                     "if it lasts %.1f s\n",
                     unsigned(controller::Fault::kCanErrorPassive), cfg.can_passive_fault_s);
      else if (can_state == device::CanControllerState::kPassive)
        std::fprintf(stderr, "exotune-controller: the CAN controller is %s again\n",
                     std::string(device::ToString(cs)).c_str());
      can_state = cs;
    }
    if (status_every > 0 && std::chrono::steady_clock::now() - last_status >
                                std::chrono::duration<double>(status_every)) {
      last_status = std::chrono::steady_clock::now();
      std::fprintf(stderr, "%s\n", StatusLine(now).c_str());
    }
  }
  loop.Join();
  quit = true;
  if (recorder) recorder->Stop();
  write_estop_frames();  // the last ticks'
  if (estop_probe && estop_probe->dropped() > 0)
    std::fprintf(stderr, "exotune-controller: --estop-log: %llu e-stop frames not written\n",
                 static_cast<unsigned long long>(estop_probe->dropped()));

  const LoopStats st = loop.stats();
  const RuntimeStatus s = rt.status();
  std::fprintf(stderr,
               "exotune-controller: stopped after %.1f s, %llu ticks, %llu overruns, jitter "
               "p99 %.0f us, CPU %.1f %%; %s\n",
               st.duration_s, static_cast<unsigned long long>(st.ticks),
               static_cast<unsigned long long>(st.overruns), st.jitter_p99_us, st.process_cpu_pct,
               StatusLine(s).c_str());
  // A motor still deactivating never got its exit frame (the bus refused every send):
  // it may hold its last command. Say so; a lab engineer must power it down.
  bool motors_exited = true;
  for (std::size_t i = 0; i < 2; ++i) {
    const auto ms = s.motor[i].state;
    if (ms == device::LifecycleState::kActive || ms == device::LifecycleState::kDeactivating) {
      motors_exited = false;
      std::fprintf(stderr,
                   "exotune-controller: warning: motor %d did not leave motor mode (its exit "
                   "frame could not be sent: %s); it may still hold its last command\n",
                   cfg.motor_ids[i], std::string(device::ToString(ms)).c_str());
    }
  }
  if (!stats_json.empty()) {
    nlohmann::ordered_json j;
    j["rate_hz"] = st.rate_hz;
    j["duration_s"] = st.duration_s;
    j["ticks"] = st.ticks;
    j["overruns"] = st.overruns;
    j["missed_deadlines"] = st.missed_deadlines;
    j["jitter_us"] = {
        {"p50", st.jitter_p50_us}, {"p99", st.jitter_p99_us}, {"max", st.jitter_max_us}};
    j["wake_latency_us"] = {
        {"p50", st.wake_p50_us}, {"p99", st.wake_p99_us}, {"max", st.wake_max_us}};
    j["compute_us"] = {
        {"p50", st.compute_p50_us}, {"p99", st.compute_p99_us}, {"max", st.compute_max_us}};
    j["cpu_pct"] = {{"loop_thread", st.loop_cpu_pct}, {"process", st.process_cpu_pct}};
    j["realtime"] = st.realtime;
    j["memory_locked"] = st.memory_locked;
    j["warnings"] = st.warnings;
    j["final_state"] = std::string(ToString(s.state));
    j["fault"] = static_cast<unsigned>(s.fault);
    j["first_cause"] = static_cast<unsigned>(s.first_cause);
    nlohmann::json recent = nlohmann::json::array();
    for (auto f : s.recent_faults) {
      if (f) recent.push_back(f);
    }
    j["recent_faults"] = recent;
    j["motors_exited"] = motors_exited;
    j["telemetry_dropped"] = s.telemetry_dropped;
    j["torque_clamped"] = s.torque_clamped;
    j["torque_limit_Nm"] = s.torque_limit_Nm;
    j["can_passive_events"] = s.can_passive_events;
    nlohmann::ordered_json imus = nlohmann::ordered_json::array();
    for (const auto& m : s.imu) {
      imus.push_back({{"samples", m.samples},
                      {"rejected", m.rejected},
                      {"out_of_order", m.out_of_order},
                      {"mismatched", m.mismatched}});
    }
    j["imus"] = imus;  // left, right, torso
    if (recorder) {
      j["rows_recorded"] = recorder->rows_written();
      j["replayable_rows"] = s.replayable_rows;
      j["record_dropped"] = recorder->dropped();
    }
    std::ofstream out(stats_json);
    out << j.dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "exotune-controller: cannot write %s\n", stats_json.c_str());
      return 1;
    }
  }
  if (recorder && (recorder->write_failed() || recorder->dropped() > 0)) {
    std::fprintf(stderr, "exotune-controller: the input log is incomplete (%llu rows dropped)\n",
                 static_cast<unsigned long long>(recorder->dropped()));
    return 1;
  }
  return 0;
#endif
}

}  // namespace exotune::controller_cli
