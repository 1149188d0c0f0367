// The console model: everything the views show, in one place (STYLE.md R12).
//
// The composition root (app/console) owns one ConsoleModel, fills it from the device
// link and the records store, and executes the UiIntents the views emit. The views
// read the model and never change it; they keep no copies of controller state. Only
// presentation state (scroll, zoom, text being typed) lives in ui::ViewState.
//
// Units: SI everywhere (rad, rad/s, N·m, W, s). Degrees and percent appear only in
// the views' format strings (STYLE.md R6).
//
// Thread safety: none. One thread (the UI loop) reads and writes the model.
#pragma once

#include <array>
#include <cstdint>
#include <exotune/controller/controller.hpp>
#include <exotune/controller/fault.hpp>
#include <exotune/controller/params.hpp>
#include <limits>
#include <string>
#include <vector>

namespace exotune::ui {

using controller::Fault;
using controller::ParamId;
using controller::ParamSet;

// [SECTION] Telemetry ring buffers

// Signals of the live traces. Values are stored in SI units.
enum class Channel : std::uint8_t {
  kHipLeft,       // hip angle [rad]
  kHipRight,      //
  kVelLeft,       // filtered hip velocity [rad/s]
  kVelRight,      //
  kTauCmdLeft,    // commanded exo torque [N·m], flexion positive
  kTauCmdRight,   //
  kTauMeasLeft,   // measured exo torque [N·m]
  kTauMeasRight,  //
  kPowLeft,       // exo power = measured torque x hip velocity [W]
  kPowRight,      //
  kAlphaLeft,     // descent certainty [0, 1]
  kAlphaRight,    //
  kBeta,          // gait / sit-to-stand blend [0, 1]
  kLoa,           // level of assistance in use [0, 1]
  // The simulator's truth (TelemetrySample::sim_truth; NaN without it), flexion positive:
  kNormLeft,   // normative hip moment of the participant [N·m]
  kNormRight,  //
  kBioLeft,    // biological moment left: normative - delivered exo torque [N·m]
  kBioRight,   //
  kCount,
};
inline constexpr std::size_t kChannelCount = static_cast<std::size_t>(Channel::kCount);

// One telemetry sample as the console receives it (one per control tick).
struct TelemetrySample {
  TelemetrySample() {  // no truth unless a filler sets it: NaN, not 0 N·m
    for (Channel c :
         {Channel::kNormLeft, Channel::kNormRight, Channel::kBioLeft, Channel::kBioRight})
      (*this)[c] = std::numeric_limits<float>::quiet_NaN();
  }
  double t_s = 0.0;  // device time
  std::array<float, kChannelCount> v{};
  std::array<bool, 2> heel_strike{};  // a heel strike this tick, per side
  // The device sent the simulator's truth (kNorm*, kBio*): exotune-controller --sim.
  bool sim_truth = false;
  float& operator[](Channel c) { return v[static_cast<std::size_t>(c)]; }
  float operator[](Channel c) const { return v[static_cast<std::size_t>(c)]; }
};

// Fixed-capacity ring of samples, all channels sampled together. Preallocated once;
// Push never allocates. Index 0 is the oldest sample held.
class TraceBuffer {
 public:
  explicit TraceBuffer(std::size_t capacity = 30000);  // 120 s at 250 Hz
  void Push(const TelemetrySample& s);
  void Clear();
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return t_.size(); }
  double time(std::size_t i) const { return t_[Wrap(i)]; }
  float value(Channel c, std::size_t i) const { return v_[static_cast<std::size_t>(c)][Wrap(i)]; }
  double newest_time() const { return size_ ? time(size_ - 1) : 0.0; }
  double oldest_time() const { return size_ ? time(0) : 0.0; }
  // First index with time >= t (size() if none); binary search, times are monotonic.
  std::size_t LowerBound(double t) const;

 private:
  std::size_t Wrap(std::size_t i) const { return (head_ + i) % t_.size(); }
  std::vector<double> t_;
  std::array<std::vector<float>, kChannelCount> v_;
  std::size_t head_ = 0;  // index of the oldest sample
  std::size_t size_ = 0;
};

// Positive work at the hip over [t0_s, t1_s], both sides, from the simulator's truth:
// the integral of max(0, moment x hip velocity) (kVel*, the law's filtered velocity) for
// the normative moment and for the biological one (normative - exo). Samples without
// truth (NaN) are skipped. reduction() is 1 - bio/normative: what the exoskeleton took
// off the participant's positive work (NaN when there is no normative positive work).
struct SimPositiveWork {
  double normative_J = 0.0, bio_J = 0.0;
  std::size_t samples = 0;
  double reduction() const;
};
SimPositiveWork ComputeSimPositiveWork(const TraceBuffer& buf, double t0_s, double t1_s);

// Marks on the time axis: heel strikes and parameter applies.
struct TraceMarker {
  enum class Kind : std::uint8_t { kHeelStrikeLeft, kHeelStrikeRight, kParamChange, kEvent };
  double t_s = 0.0;
  Kind kind = Kind::kEvent;
  std::string label;  // e.g. "v4 applied"; empty for heel strikes
};

// [SECTION] Stride statistics (the paper's phase-averaged figures)

// Torque and power of one side over the gait cycle, heel strike to heel strike, as
// mean and standard deviation over the last N strides.
class StrideStats {
 public:
  static constexpr int kBins = 51;             // 0, 2, ..., 100 % of the cycle
  static constexpr double kMinStride_s = 0.5;  // shorter or longer intervals are
  static constexpr double kMaxStride_s = 2.5;  // not strides (standing, a missed strike)

  explicit StrideStats(std::size_t keep = 10);
  // Feed every sample; a heel strike on `side` closes that side's stride.
  void Add(const TelemetrySample& s);
  void Clear();

  struct Curve {
    std::array<float, kBins> mean{}, sd{};
  };
  struct SideStats {
    Curve torque_Nm, power_W;
    int strides = 0;                 // strides in the statistics (<= keep)
    double stride_time_s = 0.0;      // mean
    double peak_extension_Nm = 0.0;  // largest extension torque over the kept strides, >= 0
    double peak_flexion_Nm = 0.0;    // largest flexion torque, >= 0
  };
  const SideStats& side(int s) const { return stats_[static_cast<std::size_t>(s)]; }
  std::size_t keep() const { return keep_; }

 private:
  struct Stride {
    std::array<float, kBins> torque{}, power{};
    double duration_s = 0.0, peak_ext = 0.0, peak_flex = 0.0;
  };
  void Close(int side);
  void Recompute(int side);
  std::size_t keep_;
  std::array<std::vector<Stride>, 2> strides_;                // ring, newest last
  std::array<std::vector<std::array<float, 3>>, 2> current_;  // (t, torque, power)
  std::array<bool, 2> started_{};
  std::array<double, 2> first_t_s_{};  // time of the strike that began the stride
  std::array<SideStats, 2> stats_{};
};

// [SECTION] Device, participant, assistance, parameters, preview, log

enum class DeviceState : std::uint8_t {
  kDisconnected,  // no device selected or its status is not arriving
  kIdle,          // connected, assistance stopped
  kAssisting,     // assistance running (LoA may be 0)
  kFault,         // a latched fault: torque ramped to zero, a clinician clears it
  kEstop,         // the stop was pressed: latched like a fault
};
std::string_view ToString(DeviceState s);

struct DeviceInfo {
  std::string id;     // device id on the network
  std::string label;  // what people call it
  bool simulated = false;
};

struct DeviceView {
  std::vector<DeviceInfo> discovered;
  std::string selected_id;  // empty: none
  DeviceState state = DeviceState::kDisconnected;
  Fault fault = Fault::kNone;    // latched fault
  Fault limit = Fault::kNone;    // a limit active now (not a fault)
  std::string firmware_profile;  // e.g. "AK80-9 fw 3 (MIT frames)"
  std::string source_label;      // where the data comes from, e.g. "local simulation"
  bool simulated = false;
  // The newest telemetry carries the simulator's moments (exotune-controller --sim): the
  // traces add the simulated biological moment. Hardware never sets it.
  bool sim_truth = false;
  double loop_hz = 0.0;
  std::uint64_t overruns = 0;
  double status_age_s = 0.0;  // time since the last status: a stale link shows
  // The quiet-standing IMU calibration of the device (numbers as on the link).
  enum class Calibration : std::uint8_t { kNone, kRunning, kDone, kRefused };
  Calibration calibration = Calibration::kNone;
  std::string calibration_text;  // what the device did, or why it refused
  // Another console controls the device (its id), "" when this one does or none does:
  // the device takes only Stop and the e-stop from here until that console is gone.
  std::string controlled_by;
  // Local simulation only: the activity being played, and the ones available.
  std::string sim_activity;
  std::vector<std::string> sim_activities;
};

struct ParticipantInfo {
  std::string code;  // de-identified
  double body_mass_kg = 70.0;
  double height_m = 1.70;
};

struct ProfileVersion {
  int version = 0;
  int parent = 0;
  double t_s = 0.0;  // session time it was made
  std::string author;
  std::string note;  // the participant's feedback that led to it
  ParamSet params;
};

struct ParticipantView {
  std::vector<ParticipantInfo> participants;
  int active = -1;  // index into participants
  bool session_active = false;
  double session_start_s = 0.0;
  std::vector<ProfileVersion> versions;  // of the active participant, oldest first
  std::string store_label;               // e.g. "in memory (storage not connected)"
  std::string store_error;               // non-empty: records are not being saved, and why
};

struct AssistanceView {
  bool running = false;
  double loa = 0.0;             // in use [0, 1]
  double loa_target = 0.0;      // requested [0, 1]
  double rate_per_s = 0.02;     // requested ramp rate [1/s]
  double rate_max_per_s = 0.1;  // the device's output.loa_rate_max
  enum class AutoRamp : std::uint8_t { kOff, kRamping, kHolding };
  AutoRamp auto_ramp = AutoRamp::kOff;
  double auto_target_Nm = 22.0;
  std::string auto_status;  // one line: what the auto-ramp is doing and why
};

// A request sent to the device and not yet answered, or the last answer.
struct ApplyStatus {
  enum class State : std::uint8_t { kNone, kPending, kAccepted, kRejected, kLost };
  State state = State::kNone;
  std::uint64_t request_id = 0;
  int version = 0;      // profile version it became (accepted)
  std::string message;  // the device's reason (rejected) or what happened
};

struct ParamsView {
  ParamSet applied = ParamSet::Defaults();  // what the device runs
  ParamSet draft = ParamSet::Defaults();    // what the clinician is editing
  int applied_version = 0;
  bool assisting = false;  // parameters that are not `live` need assistance stopped
  ApplyStatus apply;
  int DraftChanges() const;
};

// The in-silico preview of one normative activity: the law over its kinematics with
// the applied and the draft parameters (the evaluator's phase-averaged left side).
struct PreviewActivity {
  std::string name;   // file stem
  std::string label;  // what people call it, e.g. "Stair ascent"
  double sim_power_applied = 0.0, sim_power_draft = 0.0;
  double sim_torque_applied = 0.0, sim_torque_draft = 0.0;
  double peak_ext_applied_Nm = 0.0, peak_ext_draft_Nm = 0.0;
  std::vector<float> phase;                                  // 0..1
  std::vector<float> bio_torque, bio_power;                  // per kg, normative
  std::vector<float> exo_torque_applied, exo_power_applied;  // per kg
  std::vector<float> exo_torque_draft, exo_power_draft;
};

struct PreviewView {
  std::vector<PreviewActivity> activities;
  bool draft_differs = false;
  double body_mass_kg = 70.0;
  double loa = 0.3;  // level of assistance the preview was computed at
  std::string note;  // e.g. "normative data not found"
};

struct LogEntry {
  enum class Level : std::uint8_t { kInfo, kChange, kWarning, kFault };
  double t_s = 0.0;
  Level level = Level::kInfo;
  std::string text;
};

// Review of past sessions (the session log panel shows one instead of the live log).
struct SessionSummary {
  int id = 0;
  std::string label;  // e.g. "#3  2026-12-13 07:21  acclimation  34 events"
};
struct ReviewView {
  std::vector<SessionSummary> sessions;  // of the active participant, newest first
  int selected = 0;                      // 0: the live log
  std::vector<LogEntry> events;          // the selected session's, times from its start
};

// [SECTION] The model

struct ConsoleModel {
  ConsoleModel() = default;
  double now_s = 0.0;  // device time of the newest telemetry
  ReviewView review;
  DeviceView device;
  ParticipantView participant;
  AssistanceView assistance;
  ParamsView params;
  PreviewView preview;
  TraceBuffer traces;
  std::vector<TraceMarker> markers;  // oldest first; trimmed to the trace buffer
  StrideStats strides;
  std::vector<LogEntry> log;

  // Convenience for fillers: push one sample into traces, markers and strides.
  void AddTelemetry(const TelemetrySample& s);
  void AddMarker(double t_s, TraceMarker::Kind kind, std::string label);
  void Log(LogEntry::Level level, std::string text);
};

}  // namespace exotune::ui
