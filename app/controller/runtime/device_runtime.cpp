#include "runtime/device_runtime.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "runtime/faults.hpp"

namespace exotune::runtime {
namespace {

using controller::ParamId;
using controller::Spec;

constexpr const char* kImuNames[3] = {"left thigh IMU", "right thigh IMU", "torso IMU"};
constexpr Fault kStaleFault[3] = {Fault::kImuStaleLeft, Fault::kImuStaleRight,
                                  Fault::kImuStaleTorso};

bool LawRunsIn(RunState s) {
  return s == RunState::kReady || s == RunState::kAssisting || s == RunState::kStopping ||
         s == RunState::kFault || s == RunState::kStarting || s == RunState::kShuttingDown;
}

bool ValidCode(std::string_view c) {
  if (c.empty() || c.size() > 32) return false;
  for (char ch : c) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '.' || ch == '_' || ch == '-';
    if (!ok) return false;
  }
  return true;
}

void CopyCode(std::string_view s, std::array<char, 33>* out) {
  out->fill('\0');
  std::memcpy(out->data(), s.data(), std::min<std::size_t>(s.size(), 32));
}

CommandResult Ok(std::string_view text = "ok") {
  CommandResult r;
  r.accepted = true;
  r.text = text;
  return r;
}
CommandResult Refuse(Reason why, std::string_view text) {
  CommandResult r;
  r.accepted = false;
  r.reason = why;
  r.text = text;
  return r;
}

}  // namespace

std::string_view ToString(RunState s) {
  switch (s) {
    case RunState::kUnconfigured:
      return "unconfigured";
    case RunState::kStarting:
      return "starting";
    case RunState::kReady:
      return "ready";
    case RunState::kAssisting:
      return "assisting";
    case RunState::kStopping:
      return "stopping";
    case RunState::kFault:
      return "fault";
    case RunState::kShuttingDown:
      return "shutting down";
    case RunState::kStopped:
      return "stopped";
  }
  return "unknown";
}

std::string_view ToString(Reason r) {
  switch (r) {
    case Reason::kOk:
      return "ok";
    case Reason::kNotReady:
      return "not ready";
    case Reason::kFaultLatched:
      return "fault latched";
    case Reason::kRefusedWhileAssisting:
      return "refused while assisting";
    case Reason::kStaleVersion:
      return "stale parameter version";
    case Reason::kInvalidParams:
      return "invalid parameters";
    case Reason::kNotLive:
      return "parameter may not change while assisting";
    case Reason::kNonFinite:
      return "not a finite number";
    case Reason::kBadBodyMass:
      return "body mass out of range";
    case Reason::kBadParticipantCode:
      return "bad participant code";
    case Reason::kCauseActive:
      return "the fault's cause is still present";
    case Reason::kTimeout:
      return "the loop did not take the command in time";
    case Reason::kBadArgument:
      return "bad argument";
  }
  return "unknown";
}

DeviceRuntime::DeviceRuntime(const RuntimeConfig& config, DeviceSet devices)
    : cfg_(config),
      dev_(devices),
      profile_(config.profile ? *config.profile : device::ak80::DefaultProfile()),
      bus_(devices.can, profile_, config.motor_ids, config.bus),
      law_(config.rate_hz, config.params),
      period_s_(1.0 / config.rate_hz),
      params_target_(config.params),
      params_version_(config.params_version),
      fade_(config.params) {
  if (!(config.rate_hz >= 1.0 && config.rate_hz <= 1000.0))
    throw std::runtime_error("loop rate must be in [1, 1000] Hz");
  if (const auto v = controller::ValidateSet(config.params); !v.ok())
    throw std::runtime_error("parameter " + std::string(Spec(v.id).name) + ": " +
                             std::string(controller::ToString(v.error)));
  if (!law_.SetBodyMass(config.body_mass_kg))
    throw std::runtime_error("body mass must be in (20, 250) kg");
  if (!ValidCode(config.participant_code))
    throw std::runtime_error("participant code must be 1-32 of [A-Za-z0-9._-]");
  if (!devices.can) throw std::runtime_error("no CAN bus");
  for (int i = 0; i < 3; ++i) {
    if (!devices.imu[std::size_t(i)]) throw std::runtime_error(std::string("no ") + kImuNames[i]);
    imus_[std::size_t(i)] =
        std::make_unique<device::Gx5Imu>(devices.imu[std::size_t(i)], kImuNames[i]);
  }
  CopyCode(config.participant_code, &participant_);
  torque_field_max_Nm_ = std::min(-profile_.torque_Nm.min, profile_.torque_Nm.max);
  if (!(torque_field_max_Nm_ > 0.0))
    throw std::runtime_error("firmware profile " + std::string(profile_.name) +
                             ": the torque range must include zero");
  pending_loa_ = std::clamp(config.autostart_loa, 0.0, config.loa_max);
  pending_rate_ = params_target_[ParamId::kOutLoaRateMax];
  telemetry_ = std::make_unique<TelemetryQueue>();
  PublishStatus(0);
}

DeviceRuntime::~DeviceRuntime() = default;

void DeviceRuntime::Configure() {
  device::Gx5StreamConfig gx5 = cfg_.gx5;
  if (!(gx5.sample_rate_hz > 0.0)) gx5.sample_rate_hz = cfg_.rate_hz;
  for (int i = 0; i < 3; ++i) {
    std::string step;
    const device::Status s = imus_[std::size_t(i)]->Configure(gx5, cfg_.imu_command_timeout, &step,
                                                              &imu_startup_[std::size_t(i)]);
    if (!s.ok())
      throw std::runtime_error(std::string(kImuNames[i]) + ": start-up failed at '" + step +
                               "': " + std::string(device::ToString(s.code)));
  }
  bus_.Configure();
  state_ = RunState::kStarting;
  state_since_us_ = 0;
  motors_exited_ = true;  // activate at the first tick
  PublishStatus(0);
}

// --- API ------------------------------------------------------------------------------

bool DeviceRuntime::Post(const Command& c) {
  if (slot_state_.load(std::memory_order_acquire) != kEmpty) return false;
  slot_ = c;
  slot_state_.store(kPending, std::memory_order_release);
  return true;
}

std::optional<CommandResult> DeviceRuntime::TakeResult() {
  if (slot_state_.load(std::memory_order_acquire) != kDone) return std::nullopt;
  CommandResult r = result_;
  slot_state_.store(kEmpty, std::memory_order_release);
  return r;
}

CommandResult DeviceRuntime::Run(const Command& c, Timeout timeout) {
  std::lock_guard<std::mutex> l(api_mu_);
  // A previous caller that timed out may have left a claimed command: let it finish.
  const auto give_up = std::chrono::steady_clock::now() + timeout;
  while (slot_state_.load(std::memory_order_acquire) != kEmpty) {
    if (slot_state_.load(std::memory_order_acquire) == kDone) {
      slot_state_.store(kEmpty, std::memory_order_release);
      break;
    }
    if (std::chrono::steady_clock::now() >= give_up)
      return Refuse(Reason::kTimeout, "the control loop is busy; not applied");
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  slot_ = c;
  slot_state_.store(kPending, std::memory_order_release);
  for (;;) {
    const std::uint32_t s = slot_state_.load(std::memory_order_acquire);
    if (s == kDone) {
      CommandResult r = result_;
      slot_state_.store(kEmpty, std::memory_order_release);
      return r;
    }
    if (s == kPending && std::chrono::steady_clock::now() >= give_up) {
      std::uint32_t expected = kPending;
      if (slot_state_.compare_exchange_strong(expected, kEmpty, std::memory_order_acq_rel))
        return Refuse(Reason::kTimeout,
                      "the control loop did not take the command in time; "
                      "not applied");
    }
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
}

CommandResult DeviceRuntime::Start(Timeout t) {
  Command c;
  c.kind = Command::Kind::kStart;
  return Run(c, t);
}
CommandResult DeviceRuntime::Stop(Timeout t) {
  Command c;
  c.kind = Command::Kind::kStop;
  return Run(c, t);
}
CommandResult DeviceRuntime::ClearFault(Timeout t) {
  Command c;
  c.kind = Command::Kind::kClearFault;
  return Run(c, t);
}
CommandResult DeviceRuntime::SetParams(const ParamSet& p, std::uint64_t based_on, Timeout t) {
  Command c;
  c.kind = Command::Kind::kSetParams;
  c.params = p;
  c.based_on_version = based_on;
  return Run(c, t);
}
CommandResult DeviceRuntime::SetLoa(double target, double rate, Timeout t) {
  Command c;
  c.kind = Command::Kind::kSetLoa;
  c.a = target;
  c.b = rate;
  return Run(c, t);
}
CommandResult DeviceRuntime::SetParticipant(std::string_view code, double mass, Timeout t) {
  if (!ValidCode(code))
    return Refuse(Reason::kBadParticipantCode, "participant code must be 1-32 of [A-Za-z0-9._-]");
  Command c;
  c.kind = Command::Kind::kSetParticipant;
  CopyCode(code, &c.code);
  c.a = mass;
  return Run(c, t);
}
CommandResult DeviceRuntime::Calibrate(double duration_s, Timeout t) {
  Command c;
  c.kind = Command::Kind::kCalibrate;
  c.a = duration_s;
  return Run(c, t);
}
CommandResult DeviceRuntime::SetCalibration(const std::array<double, 3>& offsets, Timeout t) {
  Command c;
  c.kind = Command::Kind::kSetCalibration;
  c.offsets = offsets;
  return Run(c, t);
}

void DeviceRuntime::EStop() noexcept { estops_.fetch_add(1, std::memory_order_acq_rel); }
void DeviceRuntime::InjectNonFiniteOutput() noexcept {
  nan_injections_.fetch_add(1, std::memory_order_acq_rel);
}
void DeviceRuntime::FreezeRamp(bool frozen) noexcept {
  frozen_.store(frozen, std::memory_order_release);
}
void DeviceRuntime::RequestShutdown() noexcept { shutdown_.store(true, std::memory_order_release); }

void DeviceRuntime::SetRecordQueue(RecordQueue* rows, ParamRecordQueue* params) {
  record_ = rows;
  record_params_ = params;
  if (record_params_) {
    ParamRecord r;
    r.version = params_version_;
    r.params = params_target_;
    if (!record_params_->TryPush(r)) BreakReplay();
  }
}

RuntimeStatus DeviceRuntime::status() const {
  std::lock_guard<std::mutex> l(status_mu_);
  return status_.Read();
}

// --- The loop -------------------------------------------------------------------------

void DeviceRuntime::BreakReplay() noexcept {
  if (replay_broken_) return;
  replay_broken_ = true;
  replayable_rows_ = rows_recorded_;
}

void DeviceRuntime::Raise(Fault f, bool into_law) noexcept {
  if (!controller::IsLatching(f)) return;
  const auto v = static_cast<std::uint16_t>(f);
  const std::uint32_t bit = 1u << (v % 32);
  if (raised_mask_[v / 32 % 4] & bit) return;  // already raised since the last clear
  raised_mask_[v / 32 % 4] |= bit;
  for (std::size_t i = recent_faults_.size() - 1; i > 0; --i)
    recent_faults_[i] = recent_faults_[i - 1];
  recent_faults_[0] = v;
  ++faults_raised_;
  if (first_cause_ == Fault::kNone) first_cause_ = f;
  if (into_law) {
    // The one that latches is what the law sees (later ones change nothing in it).
    if (law_.fault() == Fault::kNone && rec_fault_ == Fault::kNone) rec_fault_ = f;
    law_.RaiseFault(f);
  }
}

void DeviceRuntime::Supervise(std::uint64_t now_us, const TickTiming& timing) noexcept {
  // CAN bus.
  // This tick's read, and the previous tick's writes.
  for (const device::Status bs : {bus_.poll_status(), bus_.send_status()}) {
    if (bs.code == device::StatusCode::kBusOff) Raise(Fault::kCanBusOff);
    if (bs.code == device::StatusCode::kInterfaceDown) Raise(Fault::kCanInterfaceDown);
  }
  // The controller state the error frames reported. Error-passive (error counters above
  // 127: bad termination, a lone node, a bitrate mismatch) still delivers frames, so it
  // is reported at once and latched only when it lasts; lost replies have their own,
  // faster fault (kActuatorReplyLost).
  const device::CanControllerState cs = bus_.can_state();
  if (cs == device::CanControllerState::kBusOff) Raise(Fault::kCanBusOff);
  if (cs == device::CanControllerState::kPassive) {
    if (!can_passive_) can_passive_since_us_ = now_us;
    can_passive_ = true;
    if (double(now_us - can_passive_since_us_) * 1e-6 > cfg_.can_passive_fault_s)
      Raise(Fault::kCanErrorPassive);
  } else {
    can_passive_ = false;
  }
  const auto& cc = bus_.counters();
  corrupt_bucket_ =
      std::max(0.0, corrupt_bucket_ + double(cc.corrupt - corrupt_seen_) - period_s_ * 1.0);
  corrupt_seen_ = cc.corrupt;
  if (corrupt_bucket_ > 3.0) Raise(Fault::kCanReplyCorrupt);
  if (cc.unknown_motor > unknown_seen_) Raise(Fault::kCanUnknownMotor);
  unknown_seen_ = cc.unknown_motor;

  // Motors.
  const auto reply_timeout_us = static_cast<std::uint64_t>(cfg_.reply_timeout_s * 1e6);
  for (std::size_t i = 0; i < bus_.size(); ++i) {
    const auto st = bus_.state(i);
    if (st == device::LifecycleState::kError) {
      switch (bus_.error(i)) {
        case device::MotorError::kNoReply:
          Raise(Fault::kActuatorReplyLost);
          break;
        case device::MotorError::kErrorByte: {
          const Fault f = FaultForErrorByte(profile_, bus_.reading(i).reply.error_code.value_or(0));
          Raise(f == Fault::kNone ? Fault::kActuatorError : f);
          break;
        }
        default:
          Raise(Fault::kCanInterfaceDown);
          break;
      }
    }
    if (st != device::LifecycleState::kActive) continue;
    if (bus_.reply_age_us(i, now_us) > reply_timeout_us) Raise(Fault::kActuatorReplyLost);
    const auto& rd = bus_.reading(i);
    if (!rd.have) continue;
    const Fault ef = FaultForErrorByte(profile_, rd.reply.error_code.value_or(0));
    if (ef != Fault::kNone) Raise(ef);
    if (rd.reply.temperature_C && *rd.reply.temperature_C > cfg_.over_temp_C)
      Raise(Fault::kActuatorOverTemp);
  }

  // IMUs (a starting GX5 may still be initialising its filter: only once the law runs).
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& imu = *imus_[i];
    if (imu.port_lost()) Raise(Fault::kImuSerialLost);
    const std::uint64_t rej = imu.counters().rejected_stretches;
    imu_reject_bucket_[i] = std::max(
        0.0, imu_reject_bucket_[i] + double(rej - imu_rejected_seen_[i]) - period_s_ * 10.0);
    imu_rejected_seen_[i] = rej;
    if (imu_reject_bucket_[i] > 10.0) Raise(Fault::kImuChecksum);
    if (state_ == RunState::kStarting && !law_started_) continue;
    if (imu.latest().seq > 0 && last_sample_us_[i] == now_us && !imu.latest().orientation_ok())
      Raise(Fault::kImuFilterInvalid);
    if (imu.stuck()) Raise(Fault::kSensorStuck);
  }

  // The loop itself.
  if (timing.late_us > static_cast<std::int64_t>(period_s_ * 1e6)) ++overruns_;
  max_late_us_ = std::max(max_late_us_, double(timing.late_us));
  if (timing.late_us > static_cast<std::int64_t>(cfg_.overrun_fault_s * 1e6))
    Raise(Fault::kTickOverrun);
}

bool DeviceRuntime::CauseActive(std::string_view* why, std::uint64_t now_us) const noexcept {
  const auto stale_us =
      static_cast<std::uint64_t>(params_target_[ParamId::kSafetyStaleTimeout] * 1e6);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& imu = *imus_[i];
    if (imu.port_lost()) {
      *why = "an IMU's serial port is lost: restart the daemon";
      return true;
    }
    if (imu.latest().seq == 0 || now_us - last_sample_us_[i] > stale_us) {
      *why = "an IMU is not streaming";
      return true;
    }
    if (!imu.latest().orientation_ok()) {
      *why = "an IMU's orientation is invalid";
      return true;
    }
    if (imu.stuck()) {
      *why = "an IMU's readings are stuck";
      return true;
    }
  }
  // Only what reading says: whether writing works again is what re-activation checks.
  const device::Status bs = bus_.poll_status();
  if (bs.code == device::StatusCode::kBusOff || bs.code == device::StatusCode::kInterfaceDown ||
      bus_.can_state() == device::CanControllerState::kBusOff) {
    *why = "the CAN bus is down or bus-off";
    return true;
  }
  if (bus_.can_state() == device::CanControllerState::kPassive) {
    *why = "the CAN controller is still error-passive";
    return true;
  }
  for (std::size_t i = 0; i < bus_.size(); ++i) {
    if (bus_.state(i) != device::LifecycleState::kActive) continue;  // re-activation checks
    const auto& rd = bus_.reading(i);
    if (bus_.reply_age_us(i, now_us) > static_cast<std::uint64_t>(cfg_.reply_timeout_s * 1e6)) {
      *why = "a motor does not reply";
      return true;
    }
    if (rd.reply.error_code.value_or(0) != 0) {
      *why = "a motor reports an error byte";
      return true;
    }
    if (rd.reply.temperature_C &&
        *rd.reply.temperature_C > cfg_.over_temp_C - cfg_.over_temp_clear_K) {
      *why = "a motor is still too hot";
      return true;
    }
  }
  return false;
}

controller::LoaRequestResult DeviceRuntime::RequestLoa(double target, double rate_per_s) noexcept {
  const auto r = law_.RequestLoa(target, rate_per_s);
  if (!r.refused) loa_asked_rate_ = rate_per_s;
  return r;
}

CommandResult DeviceRuntime::Apply(const Command& c, std::uint64_t now_us) noexcept {
  const bool assisting = state_ == RunState::kAssisting || state_ == RunState::kStopping;
  const bool ending = shutdown_.load(std::memory_order_acquire) ||
                      state_ == RunState::kShuttingDown || state_ == RunState::kStopped;
  switch (c.kind) {
    case Command::Kind::kStart: {
      if (state_ == RunState::kAssisting) return Ok("already assisting");
      if (ending) return Refuse(Reason::kNotReady, "shutting down");
      if (state_ == RunState::kFault || law_.fault() != Fault::kNone)
        return Refuse(Reason::kFaultLatched, "a fault is latched: clear it first");
      if (state_ != RunState::kReady)
        return Refuse(Reason::kNotReady, "not ready (motors or IMUs still starting)");
      const auto r = RequestLoa(pending_loa_, pending_rate_);
      state_ = RunState::kAssisting;
      state_since_us_ = now_us;
      stop_gain_ = 1.0;
      CommandResult res = Ok("assisting");
      res.loa_target = r.target;
      res.loa_rate_per_s = r.rate_per_s;
      loa_rate_ = r.rate_per_s;
      return res;
    }
    case Command::Kind::kStop: {
      if (state_ != RunState::kAssisting) return Ok("not assisting");
      RequestLoa(0.0, params_target_[ParamId::kOutLoaRateMax]);
      state_ = RunState::kStopping;
      state_since_us_ = now_us;
      return Ok("stopping: torque ramps to zero");
    }
    case Command::Kind::kClearFault: {
      if (law_.fault() == Fault::kNone && state_ != RunState::kFault) return Ok("no fault latched");
      if (ending) return Refuse(Reason::kNotReady, "shutting down");
      std::string_view why;
      if (CauseActive(&why, now_us)) return Refuse(Reason::kCauseActive, why);
      law_.ClearFault();
      rec_clear_ = true;
      estop_zero_ = false;
      std::fill(std::begin(raised_mask_), std::end(raised_mask_), 0u);
      first_cause_ = Fault::kNone;
      corrupt_bucket_ = 0.0;
      imu_reject_bucket_ = {};
      pending_loa_ = 0.0;
      if (motors_exited_ || !bus_.all_active()) {
        state_ = RunState::kStarting;
        motors_exited_ = true;  // re-activate at the next tick
      } else {
        state_ = RunState::kReady;
      }
      state_since_us_ = now_us;
      return Ok("fault cleared; Start to resume assistance");
    }
    case Command::Kind::kSetParams: {
      const auto v = controller::ValidateSet(c.params);
      if (!v.ok()) return Refuse(Reason::kInvalidParams, Spec(v.id).name);
      if (c.based_on_version != params_version_)
        return Refuse(Reason::kStaleVersion, "based on another version than the current one");
      if (assisting) {
        for (std::size_t i = 0; i < controller::kParamCount; ++i) {
          if (!controller::kParamTable[i].live && c.params.values[i] != params_target_.values[i])
            return Refuse(Reason::kNotLive, controller::kParamTable[i].name);
        }
        fade_.Begin(c.params, kCrossfade_s);
      } else {
        fade_.ApplyAtOnce(c.params, &law_);
      }
      params_target_ = c.params;
      ++params_version_;
      if (record_params_) {
        ParamRecord rec;
        rec.version = params_version_;
        rec.t_us = now_us;
        rec.crossfade_s = assisting ? kCrossfade_s : 0.0;
        rec.params = c.params;
        if (!record_params_->TryPush(rec)) BreakReplay();  // the log would lack the set
      }
      CommandResult r = Ok(assisting ? "applied with a 0.5 s cross-fade" : "applied");
      r.params_version = params_version_;
      return r;
    }
    case Command::Kind::kSetLoa: {
      const double target = c.a, rate = c.b;
      if (!std::isfinite(target) || !std::isfinite(rate))
        return Refuse(Reason::kNonFinite, "level or rate not finite");
      if (!(target >= 0.0 && target <= 1.0))
        return Refuse(Reason::kBadArgument, "level of assistance outside [0, 1]");
      if (!(rate > 0.0)) return Refuse(Reason::kBadArgument, "ramp rate must be > 0");
      if (law_.fault() != Fault::kNone)
        return Refuse(Reason::kFaultLatched, "a fault is latched: clear it first");
      const double t = std::min(target, cfg_.loa_max);
      const double r = std::min(rate, params_target_[ParamId::kOutLoaRateMax]);
      CommandResult res = Ok();
      if (state_ == RunState::kAssisting) {
        const auto lr = RequestLoa(t, r);
        if (lr.refused) return Refuse(Reason::kFaultLatched, "refused by the law");
        res.loa_target = lr.target;
        res.loa_rate_per_s = lr.rate_per_s;
        loa_rate_ = lr.rate_per_s;
      } else {
        pending_loa_ = t;
        pending_rate_ = r;
        res.loa_target = t;
        res.loa_rate_per_s = r;
        res.text = "kept for Start";
      }
      res.clamped = t != target || r != rate;
      if (res.clamped)
        res.text = t != target ? "target clamped to the device's ceiling"
                               : "rate clamped to output.loa_rate_max";
      return res;
    }
    case Command::Kind::kSetParticipant: {
      if (assisting) return Refuse(Reason::kRefusedWhileAssisting, "stop assistance first");
      if (!std::isfinite(c.a) || !law_.SetBodyMass(c.a))
        return Refuse(Reason::kBadBodyMass, "body mass must be in (20, 250) kg");
      participant_ = c.code;
      return Ok();
    }
    case Command::Kind::kCalibrate: {
      if (assisting) return Refuse(Reason::kRefusedWhileAssisting, "stop assistance first");
      const double d = c.a > 0.0 ? c.a : cfg_.calibration_s;
      if (!(d >= 0.5 && d <= 30.0))
        return Refuse(Reason::kBadArgument, "calibration time must be in [0.5, 30] s");
      for (auto& k : calib_) k.Reset();
      calib_left_s_ = d;
      calib_state_ = CalibrationState::kRunning;
      calib_text_ = "stand still";
      return Ok("calibrating: stand still");
    }
    case Command::Kind::kSetCalibration: {
      if (assisting) return Refuse(Reason::kRefusedWhileAssisting, "stop assistance first");
      for (double o : c.offsets) {
        if (!std::isfinite(o) || std::abs(o) > 0.5)
          return Refuse(Reason::kBadArgument, "offsets must be finite and within 0.5 rad");
      }
      for (std::size_t i = 0; i < 3; ++i) cfg_.mounting[i].offset_rad = c.offsets[i];
      calib_state_ = CalibrationState::kDone;
      calib_text_ = "offsets set";
      return Ok();
    }
  }
  return Refuse(Reason::kBadArgument, "unknown command");
}

void DeviceRuntime::StepCalibration(const std::array<int, 3>& fresh) noexcept {
  if (calib_state_ != CalibrationState::kRunning) return;
  for (std::size_t i = 0; i < 3; ++i) {
    if (fresh[i]) calib_[i].Add(imus_[i]->latest(), cfg_.mounting[i].sign);
  }
  calib_left_s_ -= period_s_;
  if (calib_left_s_ > 0.0) return;
  std::array<double, 3> off{};
  for (std::size_t i = 0; i < 3; ++i) {
    const char* why = nullptr;
    if (!calib_[i].Result(cfg_.calibration_reference_rad[i], &off[i], &why)) {
      calib_state_ = CalibrationState::kRefused;
      calib_text_ = why;
      return;
    }
  }
  for (std::size_t i = 0; i < 3; ++i) cfg_.mounting[i].offset_rad = off[i];
  calib_state_ = CalibrationState::kDone;
  calib_text_ = "calibrated";
}

void DeviceRuntime::BuildInput(std::uint64_t now_us, const std::array<int, 3>& fresh,
                               controller::ControllerInput* in) noexcept {
  in->t_us = now_us;
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& imu = *imus_[i];
    const auto& s = imu.latest();
    auto& t = in->thigh[i];
    t.angle_rad = device::SegmentAngle(s, cfg_.mounting[i]);
    t.accel_normal_mps2 = device::NormalSpecificForce(s, cfg_.mounting[i]);
    // Stamped with the tick's time: a fresh sample is at most one tick old, and this is
    // what a replay does (app/design/REPLAY.md, bit for bit).
    t.t_sample_us = now_us;
    t.valid = fresh[i] && s.orientation_ok() && !imu.stuck();
  }
  const auto& imu = *imus_[2];
  const auto& s = imu.latest();
  in->torso.angle_rad = device::SegmentAngle(s, cfg_.mounting[2]);
  in->torso.accel_vertical_mps2 = device::VerticalSpecificForce(s);
  in->torso.t_sample_us = now_us;
  in->torso.valid = fresh[2] && s.orientation_ok() && !imu.stuck();
}

void DeviceRuntime::Tick(std::uint64_t now_us, const TickTiming& timing) noexcept {
  if (state_ == RunState::kUnconfigured || state_ == RunState::kStopped) {
    PublishStatus(now_us);
    return;
  }
  // 0-1. Simulated world, then the devices.
  SimMoments sim_moments;
  if (dev_.sim) {
    dev_.sim->Advance(now_us);
    sim_moments = dev_.sim->Moments();
  }
  ++tick_;
  bus_.Poll(now_us);
  std::array<int, 3> fresh{};
  for (std::size_t i = 0; i < 3; ++i) {
    fresh[i] = imus_[i]->Poll(now_us) > 0 ? 1 : 0;
    if (fresh[i]) last_sample_us_[i] = now_us;
  }
  // 2. dt from the tick's sample instant, clamped.
  const double dt_max = std::max(std::min(5.0 * period_s_, 0.020), 1.25 * period_s_);
  double dt = last_now_us_ ? double(now_us - last_now_us_) * 1e-6 : period_s_;
  dt = std::clamp(dt, 0.25 * period_s_, dt_max);
  last_now_us_ = now_us;
  if (state_since_us_ == 0) state_since_us_ = now_us;

  // 3. Supervision.
  Supervise(now_us, timing);

  // 4. Between ticks: e-stop first (never queued), then one command, the cross-fade.
  const std::uint32_t e = estops_.load(std::memory_order_acquire);
  const bool estop = e != estops_taken_;
  estops_taken_ = e;
  // The law latches an e-stop itself through in.estop (so a replay of the log does too);
  // only a law that does not tick yet needs it raised.
  if (estop) {
    Raise(Fault::kEstop, !(law_started_ && LawRunsIn(state_)));
    estop_zero_ = true;
  }
  const bool frozen = frozen_.load(std::memory_order_acquire);
  law_.FreezeRamp(frozen);
  {
    std::uint32_t expected = kPending;
    if (slot_state_.compare_exchange_strong(expected, kClaimed, std::memory_order_acq_rel)) {
      // What a command does to the law is in the log: the level request (Start, a level,
      // Stop), the parameter version (its set in the sidecar), the mass, ClearFault;
      // calibration changes the inputs, which are recorded.
      result_ = Apply(slot_, now_us);
      result_.t_us = now_us;
      slot_state_.store(kDone, std::memory_order_release);
    }
  }
  // The same cross-fade code as a replay's (app/design/param_crossfade.hpp).
  fade_.Step(dt, &law_);
  StepCalibration(fresh);

  // Start-up: activate the motors, wait for every IMU.
  const bool shutting = shutdown_.load(std::memory_order_acquire);
  if (state_ == RunState::kStarting && !shutting) {
    if (motors_exited_) {
      bus_.BeginActivate(now_us);
      motors_exited_ = false;
    }
    const auto stale_us =
        static_cast<std::uint64_t>(params_target_[ParamId::kSafetyStaleTimeout] * 1e6);
    bool imus_ok = true;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto& s = imus_[i]->latest();
      imus_ok = imus_ok && s.seq > 0 && now_us - last_sample_us_[i] <= stale_us &&
                s.orientation_ok() && fresh[i];
    }
    if (bus_.all_active() && imus_ok && law_.fault() == Fault::kNone) {
      state_ = RunState::kReady;
      state_since_us_ = now_us;
      law_started_ = true;
      // The law's first tick: a fresh law whatever was raised or cleared before it.
      rec_reset_ = rec_clear_ = false;
      rec_fault_ = Fault::kNone;
      if (cfg_.autostart && !autostarted_) {
        autostarted_ = true;
        Command c;
        c.kind = Command::Kind::kStart;
        Apply(c, now_us);
      }
    } else if (double(now_us - state_since_us_) * 1e-6 > cfg_.start_timeout_s) {
      bool motor_fault = false;
      for (std::size_t i = 0; i < bus_.size(); ++i) {
        if (bus_.state(i) != device::LifecycleState::kActive) motor_fault = true;
      }
      if (motor_fault) Raise(Fault::kActuatorReplyLost);
      for (std::size_t i = 0; i < 3; ++i) {
        const auto& s = imus_[i]->latest();
        if (s.seq == 0 || now_us - last_sample_us_[i] > stale_us)
          Raise(kStaleFault[i]);
        else if (!s.orientation_ok())
          Raise(Fault::kImuFilterInvalid);
      }
    }
  }

  // 5. The law.
  controller::ControllerInput in;
  BuildInput(now_us, fresh, &in);
  in.estop = estop;
  controller::ControllerOutput out{};
  const bool law_runs = law_started_ && LawRunsIn(state_);
  // The request the law ticks with, for the record, its rate as asked (before the law's
  // clamp to its output.loa_rate_max): a replay asks the same at the same point, before
  // this tick's cross-fade step, so its law clamps it as this one did (limit 98). Before
  // any request the rate is 0: recorded as 0 at output.loa_rate_max, which a replay
  // requests to the same effect (a level of 0 needs no ramp, and the next request sets
  // both).
  const double rec_loa_target = law_.loa_target();
  const double rec_loa_rate =
      law_.loa_rate_per_s() > 0.0 ? loa_asked_rate_ : law_.params()[ParamId::kOutLoaRateMax];
  const double rec_mass_kg = law_.body_mass_kg();
  // The law calls since the last recorded row belong to this one; those after this
  // tick's Tick (a Stop's Reset, a non-finite output's fault) to the next.
  const bool rec_reset = rec_reset_, rec_clear = rec_clear_;
  const Fault rec_fault = rec_fault_;
  if (law_runs) {
    rec_reset_ = rec_clear_ = false;
    rec_fault_ = Fault::kNone;
    out = law_.Tick(in, dt);
    last_out_ = out;
  } else {
    out.fault = law_.fault();
    out.fault_gain = law_.fault() == Fault::kNone ? 1.0 : 0.0;
  }
  if (law_.fault() != Fault::kNone && state_ != RunState::kFault &&
      state_ != RunState::kShuttingDown && state_ != RunState::kStopped) {
    state_ = RunState::kFault;
    state_since_us_ = now_us;
    stop_gain_ = 1.0;
  }

  // Torque to send, in the law's frame; 6. the finite guard.
  std::array<double, 2> tau = {out.side[0].tau_cmd_Nm, out.side[1].tau_cmd_Nm};
  if (state_ == RunState::kStopping) {
    stop_gain_ = std::max(0.0, stop_gain_ - dt / cfg_.stop_ramp_s);
    for (double& t : tau) t *= stop_gain_;
  }
  const bool torque_allowed =
      law_runs && (state_ == RunState::kAssisting || state_ == RunState::kStopping ||
                   state_ == RunState::kFault);
  const std::uint32_t nan_n = nan_injections_.load(std::memory_order_acquire);
  const bool inject_nan = nan_n != nan_taken_;
  nan_taken_ = nan_n;
  for (std::size_t i = 0; i < 2; ++i) {
    double& t = tau[i];
    if (inject_nan) t = std::nan("");
    if (!torque_allowed || estop_zero_) t = 0.0;
    if (!std::isfinite(t)) {
      // Nothing finite to send: down from what the motor last got, at the fault ramp's
      // rate (a jump to 0 would be a torque step; the law's ramp takes over next tick).
      const double step = torque_field_max_Nm_ / law_.params()[ParamId::kSafetyFaultRamp] * dt;
      t = tau_sent_[i] - std::clamp(tau_sent_[i], -step, step);
      Raise(Fault::kNonFiniteOutput);
    }
  }
  // The firmware profile's torque range bounds every command, whatever the law's
  // output.torque_limit (22 N·m by default against the AK80-9's ±18 N·m field): the
  // effective limit is the smaller of the two. Clipped here, so what is sent, recorded
  // in telemetry and packed is the same number, and reported as kLimitTorqueProfile.
  limit_ = law_runs ? out.limit : Fault::kNone;
  std::array<bool, 2> profile_clipped{};
  for (std::size_t i = 0; i < 2; ++i) {
    if (std::abs(tau[i]) > torque_field_max_Nm_) {
      tau[i] = std::clamp(tau[i], -torque_field_max_Nm_, torque_field_max_Nm_);
      profile_clipped[i] = true;
      limit_ = Fault::kLimitTorqueProfile;
      ++torque_clamped_;
    }
  }

  // Endings of ramps, and shutdown.
  if (state_ == RunState::kStopping && stop_gain_ <= 0.0) {
    if (shutting) {
      bus_.BeginDeactivate(now_us);
      state_ = RunState::kShuttingDown;
    } else {
      law_.Reset();  // LoA back to 0, filters forgotten: a new Start ramps from zero
      rec_reset_ = true;
      state_ = RunState::kReady;
      stop_gain_ = 1.0;
    }
    state_since_us_ = now_us;
  }
  if (state_ == RunState::kFault) {
    const bool ramped = !law_runs || out.fault_gain <= 0.0;
    if (ramped && !motors_exited_ && ExitsMotorMode(law_.fault())) {
      bus_.BeginDeactivate(now_us);
      motors_exited_ = true;
    }
    if (ramped && shutting) {
      bus_.BeginDeactivate(now_us);
      motors_exited_ = true;
      state_ = RunState::kShuttingDown;
      state_since_us_ = now_us;
    }
  }
  if (shutting) {
    switch (state_) {
      case RunState::kAssisting:
        RequestLoa(0.0, params_target_[ParamId::kOutLoaRateMax]);
        state_ = RunState::kStopping;
        state_since_us_ = now_us;
        break;
      case RunState::kReady:
      case RunState::kStarting:
        bus_.BeginDeactivate(now_us);
        state_ = RunState::kShuttingDown;
        state_since_us_ = now_us;
        break;
      case RunState::kShuttingDown:
        if (bus_.all_inactive() ||
            double(now_us - state_since_us_) * 1e-6 > cfg_.shutdown_exit_timeout_s)
          state_ = RunState::kStopped;
        break;
      default:
        break;
    }
  }

  tau_sent_ = tau;
  // 7. Write the motors (only those in motor mode; never during deactivation).
  for (std::size_t i = 0; i < bus_.size(); ++i) {
    if (bus_.state(i) != device::LifecycleState::kActive) continue;
    bus_.SendTorque(i, cfg_.motor_sign[i] * tau[i], now_us);
  }

  // 8. Telemetry, recorded inputs, status.
  TelemetryRecord rec;
  rec.seq = tick_;
  rec.t_us = now_us;
  rec.state = state_;
  rec.dt_s = dt;
  rec.input = in;
  rec.output = law_runs ? out : last_out_;
  // The limit that bounded what was sent: the profile's range where it clipped.
  rec.output.limit = limit_;
  for (std::size_t i = 0; i < 2; ++i) {
    if (profile_clipped[i]) rec.output.side[i].limit = Fault::kLimitTorqueProfile;
  }
  rec.law_ran = law_runs;
  rec.ramp_frozen = frozen;
  rec.estop = estop;
  rec.sim = sim_moments;
  for (std::size_t i = 0; i < 2; ++i) {
    rec.torque_sent_Nm[i] = tau[i];
    const auto& rd = bus_.reading(i);
    rec.torque_measured_Nm[i] = cfg_.motor_sign[i] * rd.reply.torque_Nm;
    rec.motor_vel_rad_s[i] = cfg_.motor_sign[i] * rd.reply.velocity_rad_s;
    rec.motor_temp_C[i] = rd.reply.temperature_C.value_or(0.0);
    rec.motor_error[i] = rd.reply.error_code.value_or(0);
  }
  telemetry_->TryPush(rec);
  loop_cpu_.store(sched_getcpu(), std::memory_order_relaxed);  // vDSO/rseq: no system call
  telemetry_ready_.Notify();  // wait-free; a FUTEX_WAKE only while the bridge sleeps
  if (record_ && law_runs) {
    RecordRow row;
    row.input = in;
    row.dt_s = dt;
    row.tau_cmd_Nm = {out.side[0].tau_cmd_Nm, out.side[1].tau_cmd_Nm};
    row.limit = out.limit;
    row.loa_target = rec_loa_target;
    row.loa_rate_per_s = rec_loa_rate;
    row.params_version = params_version_;
    row.mass_kg = rec_mass_kg;
    row.law_reset = rec_reset;
    row.fault_clear = rec_clear;
    row.fault_raised = rec_fault;
    row.ramp_frozen = frozen;
    if (!record_->TryPush(row)) BreakReplay();  // a row missing: the replay would diverge
    ++rows_recorded_;
  }
  PublishStatus(now_us);
}

void DeviceRuntime::PublishStatus(std::uint64_t now_us) noexcept {
  RuntimeStatus s;
  s.t_us = now_us;
  s.ticks = tick_;
  s.state = state_;
  s.fault = law_.fault();
  s.limit = limit_;
  s.first_cause = first_cause_;
  s.recent_faults = recent_faults_;
  s.faults_raised = faults_raised_;
  s.ramp_frozen = frozen_.load(std::memory_order_relaxed);
  s.console_lost = s.ramp_frozen;
  s.loa = law_.loa();
  s.loa_target = last_out_.loa_target;
  s.loa_rate_per_s = state_ == RunState::kAssisting ? loa_rate_ : pending_rate_;
  if (state_ != RunState::kAssisting && state_ != RunState::kStopping) s.loa_target = pending_loa_;
  s.params_version = params_version_;
  s.crossfading = fade_.fading();
  s.participant_code = participant_;
  s.body_mass_kg = law_.body_mass_kg();
  for (std::size_t i = 0; i < 2; ++i) {
    auto& m = s.motor[i];
    m.state = bus_.state(i);
    m.error = bus_.error(i);
    const auto& rd = bus_.reading(i);
    m.temperature_C = rd.reply.temperature_C.value_or(0.0);
    m.error_code = rd.reply.error_code.value_or(0);
    m.reply_age_ms = double(bus_.reply_age_us(i, now_us)) * 1e-3;
    m.replies = rd.replies;
  }
  const auto stale_us =
      static_cast<std::uint64_t>(params_target_[ParamId::kSafetyStaleTimeout] * 1e6);
  for (std::size_t i = 0; i < 3; ++i) {
    auto& m = s.imu[i];
    const auto& imu = *imus_[i];
    m.streaming = imu.latest().seq > 0 && now_us - last_sample_us_[i] <= stale_us;
    m.orientation_ok = imu.latest().orientation_ok();
    m.stuck = imu.stuck();
    m.port_lost = imu.port_lost();
    m.age_ms = imu.latest().seq > 0 ? double(now_us - last_sample_us_[i]) * 1e-3 : 0.0;
    m.samples = imu.counters().samples;
    m.rejected = imu.counters().rejected_stretches;
    m.out_of_order = imu.counters().out_of_order;
    m.mismatched = imu.counters().mismatched;
    m.offset_rad = cfg_.mounting[i].offset_rad;
    m.imu_base_rate_hz = imu_startup_[i].imu_base_rate_hz;
    m.filter_base_rate_hz = imu_startup_[i].filter_base_rate_hz;
    m.imu_decimation = imu_startup_[i].imu_decimation;
    m.filter_decimation = imu_startup_[i].filter_decimation;
  }
  s.calibration = calib_state_;
  s.calibration_text = calib_text_;
  s.overruns = overruns_;
  s.max_late_us = max_late_us_;
  s.telemetry_dropped = telemetry_ ? telemetry_->dropped() : 0;
  s.record_dropped = record_ ? record_->dropped() : 0;
  s.torque_clamped = torque_clamped_;
  s.torque_limit_Nm = std::min(params_target_[ParamId::kOutTorqueLimit], torque_field_max_Nm_);
  s.can_state = bus_.can_state();
  s.can_passive_events = bus_.counters().passive_events;
  s.can_passive_s = can_passive_ ? double(now_us - can_passive_since_us_) * 1e-6 : 0.0;
  s.can_error_frames = bus_.counters().error_frames;
  s.rows_recorded = rows_recorded_;
  s.replayable_rows = replay_broken_ ? replayable_rows_ : rows_recorded_;
  status_.Write(s);
}

}  // namespace exotune::runtime
