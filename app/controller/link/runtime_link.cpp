#include "link/runtime_link.hpp"

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

namespace exotune::runtime {

link::DeviceState ToLinkState(RunState s) {
  switch (s) {
    case RunState::kReady:
      return link::DeviceState::kIdle;
    case RunState::kAssisting:
      return link::DeviceState::kAssisting;
    case RunState::kStopping:
    case RunState::kShuttingDown:
      return link::DeviceState::kStopping;
    case RunState::kFault:
      return link::DeviceState::kFaulted;
    case RunState::kUnconfigured:
    case RunState::kStarting:
    case RunState::kStopped:
      return link::DeviceState::kInit;
  }
  return link::DeviceState::kInit;
}

link::Reason ToLinkReason(Reason r) {
  switch (r) {
    case Reason::kOk:
      return link::Reason::kOk;
    case Reason::kNotReady:
      return link::Reason::kNotReady;
    case Reason::kFaultLatched:
      return link::Reason::kFaultLatched;
    case Reason::kRefusedWhileAssisting:
    case Reason::kNotLive:
      return link::Reason::kRefusedWhileAssisting;
    case Reason::kStaleVersion:
      return link::Reason::kStaleVersion;
    case Reason::kNonFinite:
      return link::Reason::kNonFinite;
    case Reason::kBadBodyMass:
      return link::Reason::kBadBodyMass;
    case Reason::kBadParticipantCode:
      return link::Reason::kBadParticipantCode;
    case Reason::kTimeout:
      return link::Reason::kLoopTimeout;
    case Reason::kInvalidParams:
    case Reason::kCauseActive:
    case Reason::kBadArgument:
      return link::Reason::kLoopRefused;
  }
  return link::Reason::kLoopRefused;
}

link::LoopVerdict RuntimeLinkSink::Apply(const link::LoopCommand& c) {
  CommandResult r;
  switch (c.kind) {
    case link::CommandKind::kSetParams:
      // The link numbers an accepted set based_on + 1; the runtime checks based_on.
      r = rt_->SetParams(c.params, c.params_version - 1);
      break;
    case link::CommandKind::kSetParticipant:
      r = rt_->SetParticipant(c.participant_code.view(), c.body_mass_kg);
      break;
    case link::CommandKind::kSetLoa:
      r = rt_->SetLoa(c.loa_target, c.loa_rate_per_s);
      break;
    case link::CommandKind::kStart:
      r = rt_->Start();
      break;
    case link::CommandKind::kStop:
      r = rt_->Stop();
      break;
    case link::CommandKind::kClearFault:
      r = rt_->ClearFault();
      break;
    case link::CommandKind::kCalibrate:
      r = rt_->Calibrate();
      break;
    case link::CommandKind::kEstop:
      rt_->EStop();
      r.accepted = true;
      r.text = "e-stop";
      break;
  }
  link::LoopVerdict v;
  v.accepted = r.accepted;
  v.reason = ToLinkReason(r.reason);
  v.text = r.text;
  v.clamped = r.clamped;
  v.loa_target = r.loa_target;
  v.loa_rate_per_s = r.loa_rate_per_s;
  v.t_us = r.t_us;
  return v;
}

void RuntimeLinkSink::OnConsolePresence(bool present) noexcept {
  // Lost means: a console had control and is gone (hold the level, freeze the ramp).
  if (present) had_console_.store(true);
  rt_->FreezeRamp(!present && had_console_.load());
}

link::TelemetrySample ToLinkTelemetry(const TelemetryRecord& r) {
  link::TelemetrySample t;
  t.seq = r.seq;
  t.t_sample_us = r.t_us;
  const auto& o = r.output;
  t.torso_rad = float(r.input.torso.angle_rad);
  t.theta_diff_rad = float(o.theta_diff_rad);
  t.theta_diff_vel_rad_s = float(o.theta_diff_vel_rad_s);
  t.beta_raw = float(o.beta_raw);
  t.beta = float(o.beta);
  t.quiet_time_s = float(o.quiet_time_s);
  t.loa = float(o.loa);
  t.loa_target = float(o.loa_target);
  t.fault_gain = float(o.fault_gain);
  t.fault = static_cast<std::uint16_t>(o.fault);
  t.limit = static_cast<std::uint16_t>(o.limit);
  t.flags = (r.state == RunState::kAssisting ? link::kFlagAssisting : 0u) |
            (r.estop ? link::kFlagEstop : 0u) |
            (r.ramp_frozen ? link::kFlagConsoleLost | link::kFlagRampFrozen : 0u);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& so = o.side[i];
    auto& ss = t.side[i];
    ss.thigh_rad = float(r.input.thigh[i].angle_rad);
    ss.hip_rad = float(so.hip_rad);
    ss.hip_vel_rad_s = float(so.hip_vel_rad_s);
    ss.tau_ext = float(so.tau_ext);
    ss.tau_flex = float(so.tau_flex);
    ss.eta_ext = float(so.eta_ext);
    ss.eta_flex = float(so.eta_flex);
    ss.tau_gait = float(so.tau_gait);
    ss.tau_sts = float(so.tau_sts);
    ss.eta_sts_vel = float(so.eta_sts_vel);
    ss.eta_sts_torso = float(so.eta_sts_torso);
    ss.tau_sts_mod = float(so.tau_sts_mod);
    ss.alpha = float(so.alpha);
    ss.attenuation = float(so.attenuation);
    ss.tau_gait_mod = float(so.tau_gait_mod);
    ss.tau_act = float(so.tau_act);
    ss.tau_scaled_Nm = float(so.tau_scaled_Nm);
    ss.tau_filtered_Nm = float(so.tau_filtered_Nm);
    ss.tau_cmd_Nm = float(r.torque_sent_Nm[i]);
    ss.tau_measured_Nm = float(r.torque_measured_Nm[i]);
    ss.motor_vel_rad_s = float(r.motor_vel_rad_s[i]);
    ss.power_W = float(r.torque_sent_Nm[i] * so.hip_vel_rad_s);
    ss.motor_temp_C = float(r.motor_temp_C[i]);
    ss.heel_strike = so.heel_strike;
    ss.limit = static_cast<std::uint16_t>(so.limit);
  }
  // --sim: the simulator's moments; hardware leaves the NaN defaults and no flag.
  t.sim_truth = r.sim.present;
  if (r.sim.present) {
    for (std::size_t i = 0; i < 2; ++i) {
      t.normative_moment_Nm[i] = float(r.sim.normative_moment_Nm[i]);
      t.bio_moment_Nm[i] = float(r.sim.bio_moment_Nm[i]);
    }
  }
  return t;
}

link::DeviceStatus ToLinkStatus(const RuntimeStatus& s) {
  link::DeviceStatus d;
  d.t_sample_us = s.t_us;
  d.state = ToLinkState(s.state);
  d.fault = s.fault;
  d.limit = s.limit;
  d.loa = s.loa;
  d.loa_target = s.loa_target;
  d.loa_rate_per_s = s.loa_rate_per_s;
  d.ramp_frozen = s.ramp_frozen;
  d.params_version = s.params_version;
  d.participant_code.Set(std::string_view(s.participant_code.data()));
  d.body_mass_kg = s.body_mass_kg;
  d.ticks = s.ticks;
  d.overruns = s.overruns;
  d.jitter_max_us = float(s.max_late_us);
  d.calibration = static_cast<std::uint8_t>(s.calibration);
  d.calibration_text.Set(s.calibration_text);
  for (std::size_t i = 0; i < 3; ++i) d.imu_offset_rad[i] = float(s.imu[i].offset_rad);
  return d;
}

namespace {

std::uint64_t MonotonicUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::uint64_t(ts.tv_sec) * 1000000u + std::uint64_t(ts.tv_nsec) / 1000u;
}

}  // namespace

TelemetryBridge::TelemetryBridge(DeviceRuntime* rt, link::LinkServer* server, std::string firmware,
                                 int fifo_priority)
    : rt_(rt), server_(server), firmware_(std::move(firmware)), fifo_priority_(fifo_priority) {
  thread_ = std::thread([this] {
    pthread_setname_np(pthread_self(), "exotune-bridge");
    if (fifo_priority_ > 0) {
      sched_param sp{};
      sp.sched_priority = fifo_priority_;
      realtime_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
    }
    // The loop notifies telemetry_ready() right after queueing each tick's record, so
    // the bridge sleeps on that futex word and writes the record at once, in this
    // thread (PublishTelemetry: no hand-over to the link's tx thread). It used to sleep
    // until the record was due and then poll in growing steps: that alone was a p50 of
    // 250 µs and a p90 of 1.4 ms of the link bench's latency (app/link/README.md).
    Notifier& ready = rt_->telemetry_ready();
    TelemetryRecord rec;
    std::uint64_t next_status_us = MonotonicUs();
    int on_cpu = -1;
    while (!stop_.load()) {
      const std::uint32_t seen = ready.value();  // before draining: no lost wake-up
      // At SCHED_FIFO, follow the loop to its CPU: the loop's wake-up of this thread is
      // then local (it runs the moment the loop sleeps) instead of an IPI to an idle CPU,
      // which on this VM cost up to a few ms (app/link/README.md "Measured").
      if (const int cpu = rt_->loop_cpu(); realtime_.load() && cpu >= 0 && cpu != on_cpu) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(cpu, &set);
        pthread_setaffinity_np(pthread_self(), sizeof set, &set);  // refused: it stays free
        on_cpu = cpu;  // asked once per CPU the loop moves to
      }
      while (rt_->telemetry().TryPop(&rec)) server_->PublishTelemetry(ToLinkTelemetry(rec));
      const std::uint64_t now_us = MonotonicUs();
      if (now_us >= next_status_us) {
        link::DeviceStatus st = ToLinkStatus(rt_->status());
        st.firmware_profile.Set(firmware_);
        server_->UpdateStatus(st);
        next_status_us += 10000;
        if (next_status_us < now_us) next_status_us = now_us + 10000;  // after a stall
      }
      const std::uint64_t t_us = MonotonicUs();
      if (t_us < next_status_us)
        ready.WaitFor(seen, std::chrono::microseconds(next_status_us - t_us));
    }
  });
}

TelemetryBridge::~TelemetryBridge() {
  stop_ = true;
  rt_->telemetry_ready().Notify();
  if (thread_.joinable()) thread_.join();
}

}  // namespace exotune::runtime
