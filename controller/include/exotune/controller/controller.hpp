// The task-agnostic hip exoskeleton controller of Zhang, Divekar, Krishnan and Gregg
// (DESIGN.md section 3), bilateral, as a pure library.
//
// Pure: no I/O, no clock (time comes in as arguments), no allocation and no
// exceptions in Tick(). Every intermediate of the law is in the output so telemetry,
// replay and the UI can show it.
//
// Conventions: angles in rad, velocities in rad/s, flexion positive. Thigh angle from
// the vertical, positive when the knee is ahead of the hip; torso angle positive for a
// forward lean; hip angle = thigh + torso. Law torques (tau_*) are in N·m per kg of
// body mass; *_Nm fields are the commanded torques after mass and level of assistance.
//
// Thread safety: none; one owner (the real-time loop) calls everything. Parameter and
// level-of-assistance changes are applied between ticks by that owner (STYLE.md R2).
#pragma once

#include <array>
#include <cstdint>
#include <exotune/controller/fault.hpp>
#include <exotune/controller/filters.hpp>
#include <exotune/controller/params.hpp>
#include <limits>

namespace exotune::controller {

enum class Side : std::uint8_t { kLeft = 0, kRight = 1 };
inline constexpr std::array<Side, 2> kSides = {Side::kLeft, Side::kRight};
constexpr std::size_t Idx(Side s) { return static_cast<std::size_t>(s); }

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What the sensors can report at all. A finite value beyond these is corrupt data, not a
// posture or a motion: it latches Fault::kInputOutOfRange like a NaN latches
// kNonFiniteInput. Segment angles are Euler angles in [-pi, pi]; the GX5's widest
// accelerometer range is +-16 g; 50 rad/s (2900 deg/s) is far beyond any hip motion.
inline constexpr double kSensorAngleMax_rad = 3.14159265358979323846;
inline constexpr double kSensorAccelMax_mps2 = 16.0 * 9.80665;
inline constexpr double kSensorHipVelMax_rad_s = 50.0;

// One thigh IMU, as the law needs it (calibrated).
struct ThighSample {
  double angle_rad = 0.0;          // thigh to vertical, knee ahead of hip positive
  double accel_normal_mps2 = 0.0;  // specific force along the thigh-normal (anterior) axis
  std::uint64_t t_sample_us = 0;   // when it was measured (device clock)
  bool valid = false;              // false: no new sample this tick (the last one is held)
};

// The torso/pelvis IMU (calibrated).
struct TorsoSample {
  double angle_rad = 0.0;             // forward lean positive
  double accel_vertical_mps2 = 9.81;  // specific force along the world vertical, up positive
  std::uint64_t t_sample_us = 0;
  bool valid = false;
};

struct ControllerInput {
  std::uint64_t t_us = 0;  // time of this tick (same clock as the samples)
  std::array<ThighSample, 2> thigh{};
  TorsoSample torso{};
  // Optional externally measured hip velocity (replay); NaN: the law differentiates
  // and filters the hip angle itself.
  std::array<double, 2> hip_vel_rad_s = {kNaN, kNaN};
  // Optional external heel strikes (force plates, foot switches): -1 = use the
  // detector, 0 = no strike this tick, 1 = a strike this tick.
  std::array<std::int8_t, 2> heel_strike = {-1, -1};
  bool estop = false;
};

// Every intermediate of one side, one tick.
struct SideOutput {
  double hip_rad = 0.0;          // hip angle the law used
  double hip_vel_rad_s = 0.0;    // hip velocity the law used: its own filtered derivative,
                                 // or ControllerInput::hip_vel_rad_s as given (unfiltered)
  double tau_ext = 0.0;          // extension spring [N·m/kg], <= 0
  double tau_flex = 0.0;         // flexion spring [N·m/kg], >= 0
  double eta_ext = 0.0;          // extension velocity sigmoid [0, 1]
  double eta_flex = 0.0;         // flexion velocity sigmoid [0, 1]
  double tau_gait = 0.0;         // eta_ext*tau_ext + eta_flex*tau_flex
  double tau_sts = 0.0;          // sit-to-stand spring, <= 0
  double eta_sts_vel = 0.0;      // sit-to-stand velocity sigmoid
  double eta_sts_torso = 0.0;    // sit-to-stand trunk-lean sigmoid
  double tau_sts_mod = 0.0;      // tau_sts * eta_sts_vel * eta_sts_torso
  double alpha = 0.0;            // descent certainty from the last heel strike
  double attenuation = 1.0;      // 1 - lambda*alpha, applied to extension only
  double tau_gait_mod = 0.0;     // attenuated gait torque
  double tau_act = 0.0;          // beta-blended law torque [N·m/kg]
  double tau_scaled_Nm = 0.0;    // tau_act * mass * LoA, before the output stage
  double tau_filtered_Nm = 0.0;  // after the 5 Hz Butterworth
  double tau_cmd_Nm = 0.0;       // after clamp, fault ramp and slew limit: to the motor
  bool heel_strike = false;      // a heel strike was detected (or given) this tick
  Fault limit = Fault::kNone;    // kLimitTorque / kLimitSlew when that limit clipped
};

struct ControllerOutput {
  std::array<SideOutput, 2> side{};
  double theta_diff_rad = 0.0;        // thigh_left - thigh_right
  double theta_diff_vel_rad_s = 0.0;  // its filtered velocity
  double beta_raw = 0.0;              // blend before smoothing
  double beta = 0.0;                  // smoothed blend: 1 = sit-to-stand, 0 = gait
  double quiet_time_s = 0.0;          // how long quiet standing has lasted
  double loa = 0.0;                   // level of assistance in use [0, 1]
  double loa_target = 0.0;
  double fault_gain = 1.0;     // 1 normally; ramps to 0 after a fault
  Fault fault = Fault::kNone;  // latched fault (kNone when healthy)
  Fault limit = Fault::kNone;  // first limit active this tick, either side
};

// What a level-of-assistance request became.
struct LoaRequestResult {
  double target = 0.0;      // accepted target, clamped to [0, 1]
  double rate_per_s = 0.0;  // accepted ramp rate, clamped to output.loa_rate_max
  bool target_clamped = false;
  bool rate_clamped = false;
  bool refused = false;  // non-finite request, or a latched fault: nothing changed
};

class Controller {
 public:
  static constexpr double kDefaultRateHz = 250.0;
  static constexpr double kDefaultBodyMassKg = 70.0;

  // rate_hz: the loop rate the filters are designed for (bilinear with pre-warping).
  // An invalid `params` (or rate) is not applied: the table defaults (250 Hz) are used
  // instead; callers that take sets from outside validate first (ValidateSet) or use
  // SetParams, which reports why.
  explicit Controller(double rate_hz = kDefaultRateHz,
                      const ParamSet& params = ParamSet::Defaults());

  // Validate and apply a whole set (between ticks). Filter coefficients are
  // recomputed only when a cut-off changed. An invalid set changes nothing.
  SetValidation SetParams(const ParamSet& params);
  const ParamSet& params() const { return params_; }

  // Participant body mass [kg], scales the law; refused (false) if not in (20, 250).
  bool SetBodyMass(double kg);
  double body_mass_kg() const { return mass_kg_; }

  // Ask for a level of assistance; the controller ramps toward it no faster than
  // min(rate_per_s, output.loa_rate_max). Refused while a fault is latched.
  LoaRequestResult RequestLoa(double target, double rate_per_s);
  // Lost console: hold the current level and freeze any ramp (true), or resume.
  void FreezeRamp(bool frozen) { ramp_frozen_ = frozen; }
  // Clear a latched fault. Assistance restarts from LoA 0 (it never jumps back).
  void ClearFault();
  // Latch a fault found outside the law (device, loop): torque ramps to zero over
  // safety.fault_ramp. Fault::kEstop (here or ControllerInput::estop) does not ramp:
  // the very next Tick commands zero torque.
  void RaiseFault(Fault f);
  Fault fault() const { return fault_; }
  double loa() const { return loa_; }
  // The request in effect: what the last accepted RequestLoa set (target 0 again after
  // a fault latched or was cleared; rate 0 before any request).
  double loa_target() const { return loa_target_; }
  double loa_rate_per_s() const { return loa_rate_; }

  // Forget all filter and detector memory (as at power-up); keeps params and mass.
  void Reset();

  // One control tick. dt_s: time since the last tick (the wrapper clamps it).
  // @note real-time safe: no allocation, no exceptions, no I/O.
  ControllerOutput Tick(const ControllerInput& in, double dt_s) noexcept;

 private:
  void UpdateDerived(bool filters_changed);
  void Latch(Fault f);

  double rate_hz_;
  ParamSet params_;
  double mass_kg_ = kDefaultBodyMassKg;

  // Derived from params (recomputed in UpdateDerived).
  BiquadCoeffs vel_lp_{};
  BiquadCoeffs torque_lp_{};
  double hs_hp_alpha_ = 0.0;

  // State (STYLE.md R3: it doubles as telemetry through the output).
  bool seeded_ = false;
  std::array<double, 2> hip_prev_rad_{};
  double diff_prev_rad_ = 0.0;
  std::array<double, 2> hip_raw_vel_{};  // last finite-difference hip velocity
  std::array<double, 2> hip_gap_s_{};    // time since that hip angle last changed
  double diff_raw_vel_ = 0.0;
  double diff_gap_s_ = 0.0;
  std::array<Biquad, 2> hip_vel_filter_{};
  Biquad diff_vel_filter_{};
  std::array<Biquad, 2> torque_filter_{};
  std::array<double, 2> tau_prev_Nm_{};
  std::array<double, 2> alpha_{};
  std::array<double, 2> alpha_decay_from_{};
  double beta_ = 0.0;
  double quiet_time_s_ = 0.0;
  // Heel-strike detector state.
  std::array<double, 2> thigh_accel_lp_{};
  double torso_accel_lp_ = 0.0;
  std::array<double, 2> since_hs_s_{};
  std::array<bool, 2> thigh_spike_prev_{};
  bool torso_spike_prev_ = false;
  // Supervision: last valid samples.
  std::array<ThighSample, 2> thigh_last_{};
  TorsoSample torso_last_{};
  bool have_thigh_[2] = {false, false};
  bool have_torso_ = false;
  // Last law output held while faulted.
  std::array<double, 2> tau_scaled_hold_Nm_{};
  ControllerOutput last_{};
  // Level of assistance.
  double loa_ = 0.0;
  double loa_target_ = 0.0;
  double loa_rate_ = 0.0;
  bool ramp_frozen_ = false;
  Fault loa_limit_ = Fault::kNone;  // what the last request was clamped by
  // Faults.
  Fault fault_ = Fault::kNone;
  double fault_gain_ = 1.0;
};

// Sigmoid sigma(x; w, phi) = 1 / (1 + exp(-w*x + phi)), safe for any finite argument.
double Sigmoid(double x, double w, double phi) noexcept;

}  // namespace exotune::controller
