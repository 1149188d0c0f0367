// The in-silico evaluator: play normative kinematics through Controller::Tick at the
// loop rate and compare the exoskeleton's torque and power with the normative
// biological ones (the paper's Table I), plus energetics and heel-strike detection.
//
// Pure computation (allocates, but does no I/O); the CSV reader is in exotune_params_io.
#pragma once

#include <cstdint>
#include <exotune/controller/controller.hpp>
#include <string>
#include <vector>

namespace exotune::controller {

enum class ActivityKind : std::uint8_t {
  kGait,        // cyclic: level walking, stair ascent (hip-intensive)
  kDescent,     // cyclic, extension attenuated by design: stair descent, ramp descent
  kSitToStand,  // single movement from seated to standing
  kStandToSit,  // single movement from standing to seated
};
std::string_view ToString(ActivityKind k);

// One activity in the project's normative format (shared/data/README.md), converted
// to the controller's conventions: radians, torso = forward lean (= -pelvis tilt).
// Vectors are sampled at `phase` (0..1, first and last rows the same point for
// cyclic activities). Moments may be NaN where not valid (estimated STS moments).
struct NormativeActivity {
  std::string name;    // file stem, e.g. "bovi2011_adult_walk_natural"
  std::string source;  // path or description, for reports
  ActivityKind kind = ActivityKind::kGait;
  bool synthetic = false;  // synthesised, not measured: never in fits or SIM tables
  double cycle_time_s = 1.0;
  double contra_strike_phase = 0.5;  // contralateral foot strike (cyclic)
  // Cyclic mean curves whose last row is not the first point again (ensemble
  // averaging leaves a gap; see assets/normative/README.md) are closed by blending
  // the last 15 % of the cycle onto the start: the largest angle gap closed [rad].
  double seam_closed_rad = 0.0;
  std::vector<double> phase;
  std::vector<double> hip_rad, thigh_rad, torso_rad, moment_Nm_per_kg;
  std::vector<double> hip_contra_rad, thigh_contra_rad, moment_contra_Nm_per_kg;
};

struct EvalOptions {
  double rate_hz = 250.0;
  double body_mass_kg = 70.0;
  // Level of assistance for the evaluation. 0.3 keeps a 70 kg participant's walking
  // peak under the 22 N·m limit with the default profile, as in the paper's protocol.
  double loa = 0.3;
  int strides = 8;         // cycles played (cyclic activities)
  int warmup_strides = 2;  // first cycles excluded (filters settle, alpha/beta settle)
  std::uint64_t seed = 1;  // IMU noise
  bool imu_noise = true;
  int bins = 101;  // phase bins of the averaged curves
};

struct ActivityResult {
  std::string name;
  ActivityKind kind = ActivityKind::kGait;
  bool synthetic = false;
  double sim_power = 0.0;   // cosine similarity, exo vs. normative biological power
  double sim_torque = 0.0;  // cosine similarity, exo vs. normative biological moment
  double exo_positive_work_J_per_kg = 0.0;       // per stride (or per movement)
  double exo_negative_work_J_per_kg = 0.0;       // per stride, <= 0
  double bio_positive_work_reduction_pct = 0.0;  // (W+norm - W+(norm - exo)) / W+norm
  double peak_extension_Nm = 0.0;                // most negative commanded torque, >= 0 here
  double peak_flexion_Nm = 0.0;
  double hs_detection_rate = kNaN;   // detected / true heel strikes (NaN: no strikes)
  double hs_timing_error_ms = kNaN;  // mean |detected - true| of the detected ones
  int hs_true = 0, hs_detected = 0, hs_false = 0;
  // Phase-averaged curves over the evaluated cycles (left side), `bins` points.
  std::vector<double> phase, exo_torque_Nm_per_kg, exo_power_W_per_kg, bio_moment_Nm_per_kg,
      bio_power_W_per_kg;
};

// The input stream of one activity, built once: it does not depend on the
// parameters, so a fit prepares each activity once and evaluates it many times.
struct PreparedActivity {
  std::string name;
  ActivityKind kind = ActivityKind::kGait;
  bool synthetic = false;
  double rate_hz = 250.0;
  std::vector<ControllerInput> inputs;   // one per tick
  std::vector<double> phase;             // movement phase per tick (NaN: not evaluated)
  std::vector<double> hip_vel_rad_s;     // true left hip velocity per tick
  std::vector<double> moment_Nm_per_kg;  // normative left hip moment per tick (NaN: invalid)
  std::vector<double> hs_true_s[2];      // true heel-strike times per side (evaluated window)
  std::size_t first_evaluated = 0;       // ticks before this are warm-up
  double evaluated_cycles = 1.0;         // strides (or movements) in the evaluated window
};
PreparedActivity PrepareActivity(const NormativeActivity& activity, const EvalOptions& options);
ActivityResult EvaluatePrepared(const ParamSet& params, const PreparedActivity& prepared,
                                const EvalOptions& options = {});

// Evaluate one activity (both sides run; the left side is reported).
ActivityResult EvaluateActivity(const ParamSet& params, const NormativeActivity& activity,
                                const EvalOptions& options = {});
std::vector<ActivityResult> Evaluate(const ParamSet& params,
                                     const std::vector<NormativeActivity>& activities,
                                     const EvalOptions& options = {});

// Cosine similarity of two equal-length vectors; NaN entries (in either) are skipped.
double CosineSimilarity(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace exotune::controller
