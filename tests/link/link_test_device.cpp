// exotune_link_test_device: a device process for the link's integration tests and bench.
//
// It runs LinkServer with a fake 250 Hz loop around the real control law (the daemon is
// not needed): synthetic walking kinematics in, the law's output out as telemetry, and the
// motor commands encoded as AK80-9 MIT frames onto an in-process CAN bus, where a monitor
// timestamps the first zero-torque frame after an e-stop (the e-stop figure).
//
//   exotune_link_test_device --domain N --device-id ID (--pki DIR | --no-security)
//       [--identity device] [--duration S] [--estop-log FILE] [--best-effort]
//       [--batch N] [--rate-limit PER_S] [--loa-max X]
// Prints "READY" on stdout once the server runs; exits 0 on SIGTERM/SIGINT or after
// --duration; 3 when the link cannot be created (reason on stderr).
#include <signal.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exotune/controller/controller.hpp>
#include <exotune/device/ak80_codec.hpp>
#include <exotune/device/sim/virtual_can_bus.hpp>
#include <exotune/link/server.hpp>
#include <string>
#include <thread>

namespace {

using namespace exotune;
using link::DeviceState;

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop.store(true); }

std::uint64_t NowUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

link::SideSample ToSide(const controller::SideOutput& s, double thigh) {
  link::SideSample o;
  o.thigh_rad = static_cast<float>(thigh);
  o.hip_rad = static_cast<float>(s.hip_rad);
  o.hip_vel_rad_s = static_cast<float>(s.hip_vel_rad_s);
  o.tau_ext = static_cast<float>(s.tau_ext);
  o.tau_flex = static_cast<float>(s.tau_flex);
  o.eta_ext = static_cast<float>(s.eta_ext);
  o.eta_flex = static_cast<float>(s.eta_flex);
  o.tau_gait = static_cast<float>(s.tau_gait);
  o.tau_sts = static_cast<float>(s.tau_sts);
  o.eta_sts_vel = static_cast<float>(s.eta_sts_vel);
  o.eta_sts_torso = static_cast<float>(s.eta_sts_torso);
  o.tau_sts_mod = static_cast<float>(s.tau_sts_mod);
  o.alpha = static_cast<float>(s.alpha);
  o.attenuation = static_cast<float>(s.attenuation);
  o.tau_gait_mod = static_cast<float>(s.tau_gait_mod);
  o.tau_act = static_cast<float>(s.tau_act);
  o.tau_scaled_Nm = static_cast<float>(s.tau_scaled_Nm);
  o.tau_filtered_Nm = static_cast<float>(s.tau_filtered_Nm);
  o.tau_cmd_Nm = static_cast<float>(s.tau_cmd_Nm);
  o.tau_measured_Nm = NAN;
  o.motor_vel_rad_s = NAN;
  o.power_W = NAN;
  o.motor_temp_C = NAN;
  o.heel_strike = s.heel_strike;
  o.limit = static_cast<std::uint16_t>(s.limit);
  return o;
}

struct Args {
  int domain = -1;
  std::string device_id, pki, identity = "device", estop_log;
  bool no_security = false, best_effort = false;
  double duration_s = 0, rate_limit = 20, loa_max = 1.0;
  int batch = 1;
};

bool Parse(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto val = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (k == "--domain")
      a->domain = std::stoi(val());
    else if (k == "--device-id")
      a->device_id = val();
    else if (k == "--pki")
      a->pki = val();
    else if (k == "--identity")
      a->identity = val();
    else if (k == "--no-security")
      a->no_security = true;
    else if (k == "--duration")
      a->duration_s = std::stod(val());
    else if (k == "--estop-log")
      a->estop_log = val();
    else if (k == "--best-effort")
      a->best_effort = true;
    else if (k == "--batch")
      a->batch = std::stoi(val());
    else if (k == "--rate-limit")
      a->rate_limit = std::stod(val());
    else if (k == "--loa-max")
      a->loa_max = std::stod(val());
    else
      return false;
  }
  return a->domain >= 0 && !a->device_id.empty() && (a->no_security || !a->pki.empty());
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!Parse(argc, argv, &args)) {
    std::fprintf(stderr,
                 "usage: exotune_link_test_device --domain N --device-id ID (--pki DIR | "
                 "--no-security) [--identity NAME] [--duration S] [--estop-log FILE] "
                 "[--best-effort] [--batch N] [--rate-limit PER_S] [--loa-max X]\n");
    return 2;
  }
  signal(SIGTERM, OnSignal);
  signal(SIGINT, OnSignal);

  link::ServerOptions so;
  so.link.domain_id = static_cast<std::uint32_t>(args.domain);
  if (!args.no_security)
    so.link.security = link::SecurityFiles::FromPkiDir(args.pki, args.identity);
  so.link.telemetry_reliable = !args.best_effort;
  so.device_id = args.device_id;
  so.telemetry_batch = args.batch;
  so.rate_limit_per_s = args.rate_limit;
  so.loa_max = args.loa_max;

  link::LoopInbox inbox;
  std::unique_ptr<link::LinkServer> server;
  try {
    server = std::make_unique<link::LinkServer>(so, inbox);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune_link_test_device: %s\n", e.what());
    return 3;
  }

  // The CAN bus: the loop's endpoint sends, the monitor's endpoint receives.
  device::sim::VirtualCanBus bus;
  device::CanBus* loop_can = bus.Connect();
  device::CanBus* monitor_can = bus.Connect();
  const auto& profile = device::ak80::DefaultProfile();
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> estop_first_frame{~0ull};  // index of the first zero frame
  FILE* estop_log = args.estop_log.empty() ? nullptr : std::fopen(args.estop_log.c_str(), "a");
  std::thread monitor([&] {
    std::uint64_t received = 0, logged_for = ~0ull;
    while (!g_stop.load()) {
      device::CanFrame f;
      if (!monitor_can->Receive(&f, device::Deadline::In(std::chrono::milliseconds(20))).ok())
        continue;
      const std::uint64_t index = received++;
      const std::uint64_t first = estop_first_frame.load();
      if (first == ~0ull || index < first || logged_for == first) continue;
      int id = 0;
      device::ak80::MitCommand cmd;
      if (device::ak80::DecodeCommand(profile, f, &id, &cmd) != device::ak80::DecodeError::kNone)
        continue;
      if (std::fabs(cmd.torque_Nm) < 0.01 && estop_log != nullptr) {
        std::fprintf(estop_log, "estop_zero_torque_frame_us %llu\n",
                     static_cast<unsigned long long>(NowUs()));
        std::fflush(estop_log);
        logged_for = first;
      }
    }
  });

  std::printf("READY\n");
  std::fflush(stdout);

  // The fake loop: 250 Hz on absolute deadlines.
  controller::Controller law;
  link::ParamCrossfade fade;
  DeviceState state = DeviceState::kIdle;
  bool estop_active = false, was_console_lost = false;
  std::string participant;
  double mass = controller::Controller::kDefaultBodyMassKg;
  std::uint64_t params_version = so.initial_params_version, tick = 0, overruns = 0;
  double jitter_max_us = 0;
  constexpr double kDt = 0.004;
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const std::uint64_t t_start = NowUs();
  while (!g_stop.load()) {
    next.tv_nsec += 4000000;
    if (next.tv_nsec >= 1000000000) {
      next.tv_nsec -= 1000000000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    const std::uint64_t now = NowUs();
    const double late_us =
        static_cast<double>(now) - (static_cast<double>(next.tv_sec) * 1e6 + next.tv_nsec / 1e3);
    jitter_max_us = std::max(jitter_max_us, late_us);
    if (late_us > 4000) ++overruns;
    if (args.duration_s > 0 && static_cast<double>(now - t_start) * 1e-6 > args.duration_s) break;

    // 1. E-stop first: zero torque from this tick, latched.
    bool zero_now = false;
    if (inbox.TakeEstop()) {
      estop_active = true;
      law.RaiseFault(controller::Fault::kEstop);
      state = DeviceState::kFaulted;
      zero_now = true;
    }
    // 2. One command at the tick boundary, applied whole or refused.
    if (const link::LoopCommand* c = inbox.PendingCommand()) {
      link::LoopVerdict v;
      switch (c->kind) {
        case link::CommandKind::kStart:
          if (law.fault() != controller::Fault::kNone) {
            v.accepted = false;
            v.reason = link::Reason::kFaultLatched;
            v.text = "fault latched";
          } else {
            state = DeviceState::kAssisting;
          }
          break;
        case link::CommandKind::kStop:
          if (state == DeviceState::kAssisting) state = DeviceState::kIdle;
          law.RequestLoa(0.0, law.params()[controller::ParamId::kOutLoaRateMax]);
          break;
        case link::CommandKind::kClearFault:
          law.ClearFault();
          estop_active = false;
          if (state == DeviceState::kFaulted) state = DeviceState::kIdle;
          break;
        default:
          v = link::ApplyToController(*c, state, &law, &fade);
          if (v.accepted && c->kind == link::CommandKind::kSetParams)
            params_version = c->params_version;
          if (v.accepted && c->kind == link::CommandKind::kSetParticipant) {
            participant = c->participant_code.str();
            mass = c->body_mass_kg;
          }
          break;
      }
      v.t_us = now;
      inbox.Complete(v);
    }
    const bool console_lost = inbox.console_lost();
    if (console_lost != was_console_lost) {  // the tests read these lines
      std::printf("%s loa=%.6f state=%s\n", console_lost ? "CONSOLE_LOST" : "CONSOLE_BACK",
                  law.loa(), std::string(link::ToString(state)).c_str());
      std::fflush(stdout);
      was_console_lost = console_lost;
    }
    law.FreezeRamp(console_lost);
    if (fade.active()) law.SetParams(fade.Step(kDt));

    // 3. Synthetic walking: 1 Hz strides, right half a stride behind.
    const double t = static_cast<double>(tick) * kDt;
    controller::ControllerInput in;
    in.t_us = now;
    const double l = 0.1 + 0.35 * std::sin(2 * M_PI * t), r = 0.1 - 0.35 * std::sin(2 * M_PI * t);
    in.thigh[0] = {l, 0.0, now, true};
    in.thigh[1] = {r, 0.0, now, true};
    in.torso = {0.05, 9.81, now, true};
    in.estop = estop_active;
    const controller::ControllerOutput out = law.Tick(in, kDt);

    // 4. Motors: the law's torque only while assisting; zero after an e-stop.
    for (int side = 0; side < 2; ++side) {
      double tau = state == DeviceState::kAssisting && !estop_active
                       ? out.side[static_cast<std::size_t>(side)].tau_cmd_Nm
                       : 0.0;
      if (!std::isfinite(tau)) tau = 0.0;
      const auto enc = device::ak80::EncodeCommand(profile, side + 1, {0, 0, 0, 0, tau});
      if (zero_now && side == 0) estop_first_frame.store(frames_sent.load());
      if (enc.ok() && loop_can->Send(enc.frame, device::Deadline::Now()).ok()) ++frames_sent;
    }

    // 5. Telemetry and status, lock-free.
    link::TelemetrySample s;
    s.seq = tick;
    s.t_sample_us = now;
    s.torso_rad = 0.05f;
    s.theta_diff_rad = static_cast<float>(out.theta_diff_rad);
    s.theta_diff_vel_rad_s = static_cast<float>(out.theta_diff_vel_rad_s);
    s.beta_raw = static_cast<float>(out.beta_raw);
    s.beta = static_cast<float>(out.beta);
    s.quiet_time_s = static_cast<float>(out.quiet_time_s);
    s.loa = static_cast<float>(out.loa);
    s.loa_target = static_cast<float>(out.loa_target);
    s.fault_gain = static_cast<float>(out.fault_gain);
    s.fault = static_cast<std::uint16_t>(out.fault);
    s.limit = static_cast<std::uint16_t>(out.limit);
    s.flags = (state == DeviceState::kAssisting ? link::kFlagAssisting : 0u) |
              (estop_active ? link::kFlagEstop : 0u) |
              (inbox.console_lost() ? link::kFlagConsoleLost | link::kFlagRampFrozen : 0u);
    s.side[0] = ToSide(out.side[0], l);
    s.side[1] = ToSide(out.side[1], r);
    server->PushTelemetry(s);

    link::DeviceStatus st;
    st.t_sample_us = now;
    st.state = state;
    st.fault = law.fault();
    st.limit = out.limit;
    st.loa = out.loa;
    st.loa_target = out.loa_target;
    st.loa_rate_per_s = law.params()[controller::ParamId::kOutLoaRateMax];
    st.ramp_frozen = inbox.console_lost();
    st.params_version = params_version;
    st.participant_code.Set(participant);
    st.body_mass_kg = mass;
    st.firmware_profile.Set(profile.name);
    st.ticks = tick;
    st.overruns = overruns;
    st.jitter_max_us = static_cast<float>(jitter_max_us);
    server->UpdateStatus(st);
    ++tick;
  }
  g_stop.store(true);
  monitor.join();
  server.reset();
  if (estop_log != nullptr) std::fclose(estop_log);
  return 0;
}
