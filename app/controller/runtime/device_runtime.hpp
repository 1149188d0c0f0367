// DeviceRuntime: the daemon's devices, state machine and one loop iteration, with the
// small thread-safe API the link (app/link) drives (app/controller/README.md "In-process
// API").
//
// One tick (STYLE.md R2), Tick(now_us):
//   0. sim only: the simulated exoskeleton advances to now_us; its moments (SimMoments)
//      go into this tick's telemetry
//   1. read the devices: CAN replies (never waiting), every IMU's bytes
//   2. dt = now - previous tick (the tick's sample instant), clamped to
//      [period/4, min(5 periods, 20 ms)]
//   3. supervise: device conditions -> faults (runtime/faults.hpp), raised into the law
//   4. apply what came in between ticks: e-stop (never queued), one pending command
//      (parameters, LoA, start/stop, clear, participant, calibration), a cross-fade step
//   5. Controller::Tick
//   6. replace a non-finite torque by the last one moved toward 0 at the fault ramp's
//      rate (and latch kNonFiniteOutput)
//   7. write the motors: torque * mounting sign, only while the motors are active
//   8. telemetry -> lock-free SPSC queue; recorded inputs -> their SPSC queue; status ->
//      a triple buffer. Nothing here locks, allocates or blocks.
//
// States: kUnconfigured --Configure()--> kStarting (motors entering motor mode at zero
// torque, waiting for every IMU) --> kReady (law ticking at LoA 0, zero torque) --Start-->
// kAssisting --Stop--> kStopping (torque ramps to zero over stop_ramp_s) --> kReady.
// Any latched fault --> kFault (the law ramps to zero over safety.fault_ramp; actuator
// faults then exit motor mode) --ClearFault--> kReady (or kStarting to re-activate).
// RequestShutdown (SIGINT/SIGTERM) --> ramp to zero --> kShuttingDown (zero torque, exit
// motor mode) --> kStopped.
//
// Thread safety: Configure/Tick on the loop thread (Configure before it starts). The API
// methods may be called from any thread: EStop/FreezeRamp/RequestShutdown are wait-free
// flags effective at the next tick; the others are applied at a tick boundary and wait
// for the loop's verdict (up to `timeout`), one at a time.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <exotune/controller/controller.hpp>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "exotune/device/ak80_actuator.hpp"
#include "exotune/device/imu_driver.hpp"
#include "param_crossfade.hpp"
#include "runtime/spsc_queue.hpp"

namespace exotune::runtime {

using controller::Fault;
using controller::ParamSet;

enum class RunState : std::uint8_t {
  kUnconfigured = 0,
  kStarting = 1,  // activating the motors, waiting for the IMUs
  kReady = 2,     // motors in motor mode at zero torque; the law ticks at LoA 0
  kAssisting = 3,
  kStopping = 4,  // Stop(): ramping to zero, then kReady
  kFault = 5,     // a latched fault; ClearFault() needed
  kShuttingDown = 6,
  kStopped = 7,  // motors out of motor mode; the loop may end
};
std::string_view ToString(RunState s);

// IMU indices.
inline constexpr int kImuLeft = 0, kImuRight = 1, kImuTorso = 2;

// Why a command was answered as it was (stable numbers).
enum class Reason : std::uint16_t {
  kOk = 0,
  kNotReady = 1,      // the device is starting, shutting down or stopped
  kFaultLatched = 2,  // clear the fault first
  kRefusedWhileAssisting = 3,
  kStaleVersion = 4,   // SetParams based on another version than the current one
  kInvalidParams = 5,  // out of bounds or inconsistent (text names the parameter)
  kNotLive = 6,        // a parameter that may not change while assisting differs
  kNonFinite = 7,
  kBadBodyMass = 8,
  kBadParticipantCode = 9,
  kCauseActive = 10,  // ClearFault: the fault's cause is still there (text says)
  kTimeout = 11,      // the loop did not take the command in time: NOT applied
  kBadArgument = 12,
};
std::string_view ToString(Reason r);

struct CommandResult {
  bool accepted = false;
  Reason reason = Reason::kOk;
  std::string_view text;  // static storage
  bool clamped = false;   // SetLoa: target or rate clamped (see the values)
  double loa_target = 0.0, loa_rate_per_s = 0.0;
  std::uint64_t params_version = 0;
  std::uint64_t t_us = 0;  // tick that applied it
};

struct RuntimeConfig {
  double rate_hz = 250.0;
  const device::ak80::FirmwareProfile* profile = nullptr;  // nullptr: the default profile
  std::array<int, 2> motor_ids = {1, 2};
  // Law torque (flexion positive) -> motor torque. Mirrored mounting: left +1, right -1.
  std::array<double, 2> motor_sign = {1.0, -1.0};
  ParamSet params = ParamSet::Defaults();
  std::uint64_t params_version = 1;
  double body_mass_kg = 70.0;
  std::string participant_code = "unset";
  double loa_max = 1.0;  // the device's ceiling on the level of assistance
  // Start assisting as soon as ready, asking for this level once at the fastest ramp the
  // profile allows (RequestLoa(loa, output.loa_rate_max)): what a replay of a recorded log
  // does (app/design/REPLAY.md).
  bool autostart = false;
  double autostart_loa = 0.0;
  double stop_ramp_s = 0.5;         // Stop()/shutdown: torque ramps to 0 over this
  double reply_timeout_s = 0.020;   // reply age beyond which kActuatorReplyLost latches
  double over_temp_C = 75.0;        // reply temperature limit (kActuatorOverTemp)
  double over_temp_clear_K = 10.0;  // ClearFault needs this far below the limit
  double overrun_fault_s = 0.020;   // a tick this late latches kTickOverrun
  // The CAN controller error-passive for longer than this latches kCanErrorPassive
  // (app/controller/README.md "Faults" says why 1 s); shorter episodes are reported.
  double can_passive_fault_s = 1.0;
  double start_timeout_s = 2.0;  // kStarting longer than this latches a fault
  // Shutdown waits this long for the motors' exit from motor mode; an exit that could
  // not be sent by then (CAN interface down) is reported, not waited for forever.
  double shutdown_exit_timeout_s = 1.0;
  double calibration_s = 3.0;  // default quiet-standing calibration time
  // IMU mounting (sign) and calibrated offsets [rad]: left, right, torso.
  std::array<device::ImuMounting, 3> mounting = {
      device::ImuMounting{1.0, 0.0}, device::ImuMounting{1.0, 0.0}, device::ImuMounting{-1.0, 0.0}};
  std::array<double, 3> calibration_reference_rad = {0.0, 0.0, 0.0};
  // The GX5 streams and the per-command timeout. The decimations come from the base
  // rates each IMU reports at start-up (Get Base Rate) and gx5.sample_rate_hz, which 0
  // makes the loop rate; a base rate that is not a whole multiple of it fails Configure.
  device::Gx5StreamConfig gx5{};
  std::chrono::milliseconds imu_command_timeout{200};
  device::Ak80BusOptions bus{};
};

// What only the simulated world knows, per side (law frame, flexion positive): the
// participant's normative hip moment and the part of it left to the participant's
// muscles once the exoskeleton's delivered torque is taken off (issue 4: the in-silico
// energetics, live). Hardware has no such truth: present is false, the moments NaN.
struct SimMoments {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  bool present = false;
  std::array<double, 2> normative_moment_Nm = {kNaN, kNaN};  // [N·m] moment/kg x mass
  std::array<double, 2> bio_moment_Nm = {kNaN, kNaN};        // [N·m] normative - exo
};

// The hook the simulated exoskeleton plugs into (nullptr on hardware).
class SimHook {
 public:
  virtual ~SimHook() = default;
  virtual void Advance(std::uint64_t now_us) = 0;
  // The moments as of the last Advance (called right after it, on the loop's thread).
  virtual SimMoments Moments() const { return {}; }
};

// What the runtime drives; not owned, must outlive it.
struct DeviceSet {
  device::CanBus* can = nullptr;
  std::array<device::SerialPort*, 3> imu{};  // left thigh, right thigh, torso
  SimHook* sim = nullptr;
};

// Timing of this tick, from the loop (RtLoop) or a test.
struct TickTiming {
  std::int64_t late_us = 0;  // wake-up minus deadline
};

// One tick's telemetry (trivially copyable: crosses the lock-free queue).
struct TelemetryRecord {
  std::uint64_t seq = 0;
  std::uint64_t t_us = 0;
  RunState state = RunState::kUnconfigured;
  double dt_s = 0.0;
  controller::ControllerInput input{};
  controller::ControllerOutput output{};
  bool law_ran = false;                        // output is this tick's (else zero/held)
  std::array<double, 2> torque_sent_Nm{};      // law frame (flexion positive), after guards
  std::array<double, 2> torque_measured_Nm{};  // motor replies, law frame
  std::array<double, 2> motor_vel_rad_s{};     // law frame
  std::array<double, 2> motor_temp_C{};
  std::array<std::uint8_t, 2> motor_error{};
  bool ramp_frozen = false;
  bool estop = false;
  SimMoments sim{};  // --sim only (present); NaN on hardware
};
using TelemetryQueue = SpscQueue<TelemetryRecord, 1024>;  // about 4 s at 250 Hz

// The law's inputs of one tick, for --record-inputs (formatted off the loop thread).
struct RecordRow {
  controller::ControllerInput input{};
  double dt_s = 0.0;
  std::array<double, 2> tau_cmd_Nm{};
  Fault limit = Fault::kNone;  // the law's (ControllerOutput::limit; not the profile's 100)
  // The law's level-of-assistance request when the tick began (app/design/REPLAY.md),
  // the rate as the runtime asked for it (the law may have clamped it).
  double loa_target = 0.0, loa_rate_per_s = 0.0;
  // What else the law saw at this tick boundary (app/design/replay_log.hpp, LawEvents):
  // the parameter version it runs (or fades to), its body mass, a Reset (the end of a
  // Stop's ramp), a ClearFault, a fault raised into it from outside, the frozen ramp.
  std::uint64_t params_version = 0;
  double mass_kg = 0.0;
  bool law_reset = false, fault_clear = false, ramp_frozen = false;
  Fault fault_raised = Fault::kNone;
};
using RecordQueue = SpscQueue<RecordRow, 8192>;  // about 33 s at 250 Hz

// A parameter set the law was given, for the recording's sidecar (LOG.params.jsonl):
// the version, the tick that applied it (0: the set the runtime started with) and how
// (crossfade_s 0: at once).
struct ParamRecord {
  std::uint64_t version = 0;
  std::uint64_t t_us = 0;
  double crossfade_s = 0.0;
  ParamSet params{};
};
using ParamRecordQueue = SpscQueue<ParamRecord, 64>;

struct MotorStatus {
  device::LifecycleState state = device::LifecycleState::kUnconfigured;
  device::MotorError error = device::MotorError::kNone;
  double temperature_C = 0.0;
  std::uint8_t error_code = 0;
  double reply_age_ms = 0.0;
  std::uint64_t replies = 0;
};

struct ImuStatus {
  bool streaming = false;  // a sample within safety.stale_timeout
  bool orientation_ok = false;
  bool stuck = false;
  bool port_lost = false;
  double age_ms = 0.0;  // since the last sample
  std::uint64_t samples = 0, rejected = 0;
  // Packets discarded unused (ImuCounters): time not after the last sample's, or a filter
  // packet from another instant than its sensor packet.
  std::uint64_t out_of_order = 0, mismatched = 0;
  double offset_rad = 0.0;  // calibrated mounting offset in use
  // Read at start-up (Get Base Rate) and the decimations sent for them.
  std::uint16_t imu_base_rate_hz = 0, filter_base_rate_hz = 0;
  std::uint16_t imu_decimation = 0, filter_decimation = 0;
};

enum class CalibrationState : std::uint8_t { kNone, kRunning, kDone, kRefused };

// A snapshot of everything the console shows (trivially copyable).
struct RuntimeStatus {
  std::uint64_t t_us = 0, ticks = 0;
  RunState state = RunState::kUnconfigured;
  Fault fault = Fault::kNone;  // latched (kNone: healthy)
  Fault limit = Fault::kNone;
  Fault first_cause = Fault::kNone;              // the first fault raised since the last clear
  std::array<std::uint16_t, 8> recent_faults{};  // faults raised, newest first
  std::uint32_t faults_raised = 0;
  bool console_lost = false, ramp_frozen = false;
  double loa = 0.0, loa_target = 0.0, loa_rate_per_s = 0.0;
  std::uint64_t params_version = 0;
  bool crossfading = false;
  std::array<char, 33> participant_code{};
  double body_mass_kg = 0.0;
  std::array<MotorStatus, 2> motor{};
  std::array<ImuStatus, 3> imu{};
  CalibrationState calibration = CalibrationState::kNone;
  std::string_view calibration_text;  // static storage
  std::uint64_t overruns = 0;
  double max_late_us = 0.0;
  std::uint64_t telemetry_dropped = 0, record_dropped = 0;
  // Torque: the effective limit, min(output.torque_limit, the firmware profile's torque
  // range), and the motor commands the profile's range clipped (limit then reads
  // kLimitTorqueProfile, 100). Clipped in the runtime before packing, never by the codec.
  double torque_limit_Nm = 0.0;
  std::uint64_t torque_clamped = 0;
  // CAN controller state from the bus's error frames; error-passive episodes (each one
  // also a warning from the daemon) and how long the current one has lasted.
  device::CanControllerState can_state = device::CanControllerState::kActive;
  std::uint64_t can_passive_events = 0;
  double can_passive_s = 0.0;
  std::uint64_t can_error_frames = 0;
  // Recorded rows a replay reproduces bit for bit: every row, unless a row or a
  // parameter set could not be queued (the writer fell ~30 s behind), which ends the
  // replayable part there. Everything the law saw is in the log: the level request,
  // parameter versions (the sets in the sidecar), mass, Reset, ClearFault, faults raised
  // into the law and the frozen ramp (app/design/REPLAY.md "Recording").
  std::uint64_t rows_recorded = 0, replayable_rows = 0;
};

class DeviceRuntime {
 public:
  DeviceRuntime(const RuntimeConfig& config, DeviceSet devices);
  ~DeviceRuntime();
  DeviceRuntime(const DeviceRuntime&) = delete;
  DeviceRuntime& operator=(const DeviceRuntime&) = delete;

  // Setup (throws std::runtime_error naming the device): the GX5 start-up sequence on
  // every IMU, then the CAN bus read-only. After this the state is kStarting.
  void Configure();

  // One loop iteration at host time now_us. @note real-time safe.
  void Tick(std::uint64_t now_us, const TickTiming& timing = {}) noexcept;
  bool finished() const { return state_ == RunState::kStopped; }

  // --- API (any thread) -------------------------------------------------------------
  using Timeout = std::chrono::milliseconds;
  static constexpr Timeout kDefaultTimeout{250};
  CommandResult Start(Timeout timeout = kDefaultTimeout);
  CommandResult Stop(Timeout timeout = kDefaultTimeout);
  CommandResult ClearFault(Timeout timeout = kDefaultTimeout);
  // A whole set, based on the version the caller saw. While assisting only `live`
  // parameters may differ; they cross-fade over kCrossfade_s.
  CommandResult SetParams(const ParamSet& params, std::uint64_t based_on_version,
                          Timeout timeout = kDefaultTimeout);
  // Target in [0, 1] (clamped to loa_max), rate > 0 (clamped to output.loa_rate_max).
  // While ready the target is kept for Start; while assisting it is asked for at once.
  CommandResult SetLoa(double target, double rate_per_s, Timeout timeout = kDefaultTimeout);
  // Refused while assisting or stopping. code: 1-32 of [A-Za-z0-9._-].
  CommandResult SetParticipant(std::string_view code, double mass_kg,
                               Timeout timeout = kDefaultTimeout);
  // Quiet-standing calibration over duration_s (0: config default); refused while
  // assisting. The result comes in the status (calibration, imu[].offset_rad).
  CommandResult Calibrate(double duration_s = 0.0, Timeout timeout = kDefaultTimeout);
  // Offsets stored with the participant [rad] (left, right, torso); refused while assisting.
  CommandResult SetCalibration(const std::array<double, 3>& offsets_rad,
                               Timeout timeout = kDefaultTimeout);
  // Wait-free, never queued behind other commands. At the next tick the motors get 0 N·m
  // (no ramp: issue 5, "e-stop to zero-torque frame"), kEstop latches, and zero torque
  // is sent until ClearFault.
  void EStop() noexcept;
  // E-stops the loop has taken so far (at step 4 of a tick). Loop thread only: for a CanBus
  // the loop sends through (EstopFrameProbe, --estop-log), which so knows that the frames
  // sent after a change are the e-stop tick's.
  std::uint32_t estops_taken() const noexcept { return estops_taken_; }
  // Fault injection, wait-free: the law's torque at the next tick is taken as NaN. The
  // law cannot produce one itself (float32 samples, double arithmetic, infinities
  // clamped to its limit), so this is how step 6's guard and fault 36's reaction are
  // checked on the frames sent (tests, and `inject nan_torque` with --commands).
  void InjectNonFiniteOutput() noexcept;
  // Lost console (true): hold the level, freeze any ramp in progress; false: resume.
  void FreezeRamp(bool frozen) noexcept;
  // SIGINT/SIGTERM: ramp to zero, exit motor mode, then finished().
  void RequestShutdown() noexcept;

  RuntimeStatus status() const;
  const ParamSet& params_unsafe() const { return params_target_; }  // loop thread only
  TelemetryQueue& telemetry() { return *telemetry_; }
  // Notified by the loop right after each tick's record is queued: the telemetry
  // consumer sleeps on it (TelemetryBridge) instead of guessing when the record comes.
  Notifier& telemetry_ready() { return telemetry_ready_; }
  // The CPU the loop ran its last tick on (-1 before the first): the bridge runs there,
  // so the loop's wake-up of it never waits for another (virtual) CPU to come out of idle.
  int loop_cpu() const { return loop_cpu_.load(std::memory_order_relaxed); }
  // --record-inputs: rows go to `rows`, the parameter sets the law is given to `params`
  // (the set in use first). Set before the loop starts.
  void SetRecordQueue(RecordQueue* rows, ParamRecordQueue* params = nullptr);
  const RuntimeConfig& config() const { return cfg_; }

  // Non-blocking form of the commands, for a single-threaded test driving Tick() itself:
  // Post() places the command (false if one is pending), the next Tick applies it, and
  // TakeResult() returns the verdict once.
  struct Command;
  bool Post(const Command& c);
  std::optional<CommandResult> TakeResult();

  static constexpr double kCrossfade_s = 0.5;

  struct Command {
    enum class Kind : std::uint8_t {
      kStart,
      kStop,
      kClearFault,
      kSetParams,
      kSetLoa,
      kSetParticipant,
      kCalibrate,
      kSetCalibration,
    };
    Kind kind = Kind::kStop;
    ParamSet params{};
    std::uint64_t based_on_version = 0;
    double a = 0.0, b = 0.0;  // loa target/rate, mass, calibration duration
    std::array<double, 3> offsets{};
    std::array<char, 33> code{};
  };

 private:
  CommandResult Run(const Command& c, Timeout timeout);
  CommandResult Apply(const Command& c, std::uint64_t now_us) noexcept;
  void Supervise(std::uint64_t now_us, const TickTiming& timing) noexcept;
  // Latches f in the law (into_law) and in the runtime's fault list.
  void Raise(Fault f, bool into_law = true) noexcept;
  // law_.RequestLoa, remembering the rate asked for (the recorded loa_rate_per_s).
  controller::LoaRequestResult RequestLoa(double target, double rate_per_s) noexcept;
  void BreakReplay() noexcept;
  bool CauseActive(std::string_view* why, std::uint64_t now_us) const noexcept;
  void BuildInput(std::uint64_t now_us, const std::array<int, 3>& fresh,
                  controller::ControllerInput* in) noexcept;
  void StepCalibration(const std::array<int, 3>& fresh) noexcept;
  void PublishStatus(std::uint64_t now_us) noexcept;

  RuntimeConfig cfg_;
  DeviceSet dev_;
  const device::ak80::FirmwareProfile& profile_;
  device::Ak80Bus bus_;
  std::array<std::unique_ptr<device::Gx5Imu>, 3> imus_;
  std::array<device::Gx5StartupInfo, 3> imu_startup_{};
  controller::Controller law_;
  double period_s_;

  // Loop-thread state.
  RunState state_ = RunState::kUnconfigured;
  std::uint64_t tick_ = 0;
  std::uint64_t last_now_us_ = 0;
  std::uint64_t state_since_us_ = 0;
  std::array<std::uint64_t, 3> last_imu_seq_{};
  std::array<std::uint64_t, 3> last_sample_us_{};
  std::array<double, 3> imu_reject_bucket_{};
  std::array<std::uint64_t, 3> imu_rejected_seen_{};
  double corrupt_bucket_ = 0.0;
  std::uint64_t corrupt_seen_ = 0, unknown_seen_ = 0;
  double stop_gain_ = 1.0;
  bool shutdown_ramp_ = false;
  bool motors_exited_ = false;
  bool law_started_ = false;  // the law has ticked (all IMUs were there at least once)
  bool autostarted_ = false;
  bool replay_broken_ = false;
  bool estop_zero_ = false;  // an e-stop is latched: 0 N·m regardless of the law's ramp
  std::uint64_t rows_recorded_ = 0, replayable_rows_ = 0;
  // Law calls since the last recorded row, for the next one (RecordRow).
  bool rec_reset_ = false, rec_clear_ = false;
  Fault rec_fault_ = Fault::kNone;
  Fault first_cause_ = Fault::kNone;
  std::array<std::uint16_t, 8> recent_faults_{};
  std::uint32_t faults_raised_ = 0;
  std::uint32_t raised_mask_[4] = {0, 0, 0, 0};  // faults raised since the last clear
  double pending_loa_ = 0.0, pending_rate_ = 0.0;
  double loa_rate_ = 0.0;
  // The rate of the last request the law accepted, as asked: the law clamps it to its own
  // output.loa_rate_max (then limit 98 while the ramp runs), so the log records it
  // unclamped and a replay's request is clamped the same way (app/design/REPLAY.md).
  double loa_asked_rate_ = 0.0;
  ParamSet params_target_;
  std::uint64_t params_version_;
  replay::ParamCrossfade fade_;  // the law's set, and the fade to params_target_
  std::array<char, 33> participant_{};
  std::array<device::StandingCalibrator, 3> calib_{};
  double calib_left_s_ = 0.0;
  CalibrationState calib_state_ = CalibrationState::kNone;
  std::string_view calib_text_;
  std::uint64_t overruns_ = 0;
  double max_late_us_ = 0.0;
  std::uint64_t torque_clamped_ = 0;
  double torque_field_max_Nm_ = 0.0;  // the profile's torque range, symmetric
  Fault limit_ = Fault::kNone;        // this tick's limit: the law's, or the profile's
  bool can_passive_ = false;
  std::uint64_t can_passive_since_us_ = 0;
  std::uint32_t estops_taken_ = 0;
  std::uint32_t nan_taken_ = 0;
  std::array<double, 2> tau_sent_{};  // last tick's torque (law frame), for the finite guard
  controller::ControllerOutput last_out_{};

  // Cross-thread.
  std::atomic<std::uint32_t> estops_{0};
  std::atomic<std::uint32_t> nan_injections_{0};
  std::atomic<bool> frozen_{false};
  std::atomic<bool> shutdown_{false};
  std::mutex api_mu_;  // serialises API callers; the loop never takes it
  enum : std::uint32_t { kEmpty = 0, kPending = 1, kClaimed = 2, kDone = 3 };
  std::atomic<std::uint32_t> slot_state_{kEmpty};
  Command slot_{};
  CommandResult result_{};
  std::unique_ptr<TelemetryQueue> telemetry_;
  Notifier telemetry_ready_;
  std::atomic<int> loop_cpu_{-1};
  RecordQueue* record_ = nullptr;
  ParamRecordQueue* record_params_ = nullptr;
  mutable std::mutex status_mu_;  // readers only
  mutable LatestValue<RuntimeStatus> status_;
};

}  // namespace exotune::runtime
