// Phase-1 parameter design (issue 3, DESIGN.md section 4): fit parameters of the law so
// that its torque, fed with normative kinematics through the real Controller::Tick
// (10 Hz velocity and 5 Hz torque filters in the loop, 250 Hz), matches the normative
// biological hip moment across activities.
//
// The objective, per activity a with weight w_a (normalised by the sum of weights),
// over the evaluator's phase-averaged curves (bins where the moment is known):
//   torque  E_a = sum_b (tau_b / LoA - m_b)^2 / sum_b m_b^2
//           tau_b is the commanded torque per kg at the evaluation's level of
//           assistance, so tau_b / LoA is the law's own torque: the law is fitted to
//           the full biological moment, and at LoA 0.3 it delivers 30 % of it. Like
//           is compared with like; the 22 N·m clamp and slew limit stay in the loop.
//   sign    S_a = sum_b max(0, -(tau_b / LoA) m_b) / sum_b m_b^2
//           assistance against the biological moment, weighted by how much.
//   power   P_a = 1 - cos(exo power, biological power)   (the paper's Table I SIM)
//           NOT in the paper: DESIGN.md section 4 measured that torque least squares
//           alone reaches a walking power SIM of only ~0.78 on this data.
//   magnitude  M = sum_{a in R} w'_a ln(|tau/LoA|_a / |m|_a)^2, over the magnitude
//           reference activities R (level walking for the gait fit, none for fit-sts;
//           w' their weights normalised over R), |.| the RMS over the bins. With R
//           set, the other activities' torque error is taken at their best scale,
//           1 - SIM_torque^2: the one gain is anchored on R, their shape is theirs.
//           NOT in the paper. One common gain scales the whole gait torque (it is
//           linear in k_ext and k_flex), and without this term that gain is pulled
//           below the biological magnitude: stair ascent (5 of the 10.25 default
//           weight) gets about twice walking's torque per unit of moment from the
//           linear springs at its 67 deg of flexion, and the static term is quadratic
//           in the gain. The fitted law then gave 28-36 % of the walking moment at
//           LoA 1 (7-11 N·m peak extension for 70 kg). M anchors the gain so that at
//           LoA 1 the law delivers the full biological moment of level walking
//           (DESIGN.md section 4: the law's torque matches the biological moment).
// plus, once, the static term Z = sum_sides (tau(0) / s0)^2: the law's torque per kg
// with every angle and velocity zero (quiet standing in the calibrated posture), after
// the filters and the blend settle; quiet standing must be quiet. tau is the law's
// output tau_act by default, or the basis layer (ObjectiveTerms::static_at_basis).
//   J = c_torque * sum_a w_a E_a + c_sign * sum_a w_a S_a + c_power * sum_a w_a P_a
//       + c_magnitude * M + c_static * Z.
//
// Optimiser: NLopt (the library Debian ships), LN_BOBYQA (bounded, derivative-free,
// quadratic models) in coordinates normalised to [0, 1] per parameter; multi-start
// from the start point and seeded random points, then a tight polish of the best.
// Deterministic for a given seed: the random starts come from our own SplitMix64 and
// BOBYQA itself draws no random numbers.
//
// Setup-time code: allocates and throws. Not for the real-time path.
#pragma once

#include <cstdint>
#include <exotune/controller/evaluator.hpp>
#include <exotune/controller/params.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace exotune::design {

// Bad problem (bounds, start point, weights, data): the caller's input is wrong.
class FitInputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};
// The optimiser failed or did not converge within its budget.
class FitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One fitted quantity: a single value written to every parameter in `ids`. Per-side
// pairs are tied (left = right): the normative data are one mean curve for both sides.
struct FreeParam {
  std::string name;  // "gait.k_ext" for a tied pair, else the table name
  std::vector<controller::ParamId> ids;
  double min = 0.0;  // bounds in SI units, within the table's
  double max = 0.0;
};

// The gait springs and their sigmoids: k_ext, theta_ext_eq, k_flex, theta_flex_eq,
// w_ext, phi_ext, w_flex, phi_flex, with the table's bounds.
std::vector<FreeParam> GaitFreeParams();
// The sit-to-stand spring and its modulations: sts.k, w_vel, phi_vel, w_torso, phi_torso.
std::vector<FreeParam> StsFreeParams();

// Values of the free parameters in `p` (the left one of a tied pair).
std::vector<double> ValuesOf(const std::vector<FreeParam>& free, const controller::ParamSet& p);
// `base` with the free parameters set to `x`.
controller::ParamSet WithValues(const std::vector<FreeParam>& free, const std::vector<double>& x,
                                controller::ParamSet base);

// Coefficients of the objective's terms (see the top of this file).
struct ObjectiveTerms {
  double torque = 1.0;
  double sign = 1.0;
  // 10: with 1, the torque term dominates and walking power SIM stays near 0.82; with
  // 10, it reaches 0.92-0.975 at a small cost in torque tracking (app/design/FIT.md).
  double power = 10.0;
  // 10: keeps the walking RMS within a few per cent of the biological one (a 10 %
  // shortfall costs 0.11) against the pull of stair ascent and the static term.
  double magnitude = 10.0;
  // 0.3: the term is quadratic in the absolute torque, so at the full walking magnitude
  // 1 costs 0.01-0.03 of walking power SIM for 0.17 N·m less standing torque at LoA 1
  // (70 kg: 0.92 against 1.09 N·m; app/design/FIT.md).
  double static_torque = 0.3;
  // s0: a standing torque of 0.03 N·m/kg (0.6 N·m at LoA 0.3 for 70 kg) costs 1.
  double static_scale_Nm_per_kg = 0.03;
  // Where the static torque is taken: the law's output tau_act (after the gait/STS
  // blend, which mutes the gait springs when the thighs are together and still), or
  // the basis layer (gait springs + sit-to-stand spring, before the blend).
  bool static_at_basis = false;
};

struct ObjectiveValue {
  double total = 0.0;
  double torque = 0.0;  // sum_a w_a E_a (weights normalised to sum 1)
  double sign = 0.0;
  double power = 0.0;
  double magnitude = 0.0;      // M
  double static_torque = 0.0;  // Z
};

struct FitProblem {
  std::vector<controller::NormativeActivity> activities;
  std::vector<double> weights;  // one per activity, >= 0; 0 leaves it out of the objective
  // One per activity: whose magnitude the law must deliver at LoA 1 (the magnitude
  // term). Empty: every activity of kind kGait with a weight > 0. Only those with a
  // weight > 0 count; none at all leaves the magnitude term at 0.
  std::vector<bool> magnitude_reference;
  controller::ParamSet base;  // everything not fitted
  std::vector<FreeParam> free;
  std::vector<double> start;  // one per free parameter, within its bounds
  ObjectiveTerms terms;
  controller::EvalOptions eval;  // the evaluation inside the objective
};

struct OptimizerSettings {
  int starts = 12;                // the start point + (starts - 1) seeded random points
  int max_evals_per_start = 400;  // exploration budget of each start
  double explore_ftol_rel = 1e-4;
  int polish_max_evals = 3000;  // the best start is polished until it converges
  double polish_ftol_rel = 1e-7;
  double polish_xtol_abs = 1e-6;  // in normalised coordinates (share of the bound range)
  std::uint64_t seed = 1;
};

struct StartReport {
  std::vector<double> x0, x;  // SI
  double objective = 0.0;
  int evaluations = 0;
  std::string stop;  // NLopt's reason
};

struct FitResult {
  controller::ParamSet params;  // base with the fitted values
  std::vector<double> x;        // fitted values, SI, one per free parameter
  ObjectiveValue objective;
  ObjectiveValue start_objective;  // at the start point, for comparison
  int evaluations = 0;             // objective evaluations, all stages
  std::string polish_stop;         // NLopt's reason the polish stopped
  std::vector<StartReport> starts;
};

// Name of the optimiser as recorded in provenance, e.g. "NLopt 2.7.1 LN_BOBYQA".
std::string OptimizerName();

// The objective over prepared activities (PrepareActivity with problem.eval). Exposed
// for tests and reports; Fit builds its own.
class Objective {
 public:
  explicit Objective(const FitProblem& problem);  // throws FitInputError (CheckProblem)
  ObjectiveValue At(const controller::ParamSet& p) const;
  ObjectiveValue AtValues(const std::vector<double>& x) const;
  const FitProblem& problem() const { return problem_; }

 private:
  FitProblem problem_;
  std::vector<controller::PreparedActivity> prepared_;  // empty where the weight is 0
  std::vector<double> weight_;                          // normalised
  std::vector<double> magnitude_weight_;                // normalised over the magnitude references
  bool anchored_ = false;                               // a magnitude term with a reference is on
};

// Throws FitInputError naming the cause: no free parameter, bounds outside the
// table's or empty, a start point outside its bounds, weights of the wrong count,
// negative or not finite, or all zero.
void CheckProblem(const FitProblem& problem);

// Multi-start bounded fit. Throws FitInputError (bad problem) or FitError (NLopt
// failed, the objective was not finite, or the polish did not converge within
// polish_max_evals).
FitResult Fit(const FitProblem& problem, const OptimizerSettings& settings);

}  // namespace exotune::design
