// Phase-1 fit: objective over the evaluator and the NLopt multi-start (see fit.hpp).
#include "exotune/design/fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <sstream>

namespace exotune::design {
namespace ctl = exotune::controller;
using ctl::ParamId;

namespace {

FreeParam Tied(ParamId left) {
  const auto& s = ctl::Spec(left);
  std::string name(s.name);
  if (s.side == ctl::ParamSide::kLeft) name = name.substr(0, name.rfind('.'));
  FreeParam f{name, {left}, s.min, s.max};
  if (s.side == ctl::ParamSide::kLeft) f.ids.push_back(ctl::Twin(left));
  return f;
}

// SplitMix64: a tiny, well-known generator, the same on every standard library.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  double Uniform() {  // [0, 1)
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return double(z >> 11) * (1.0 / 9007199254740992.0);
  }

 private:
  std::uint64_t s_;
};

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The law's torque with every angle and velocity zero, after the filters and the blend
// settle, both sides [N·m/kg]: its output tau_act, or the basis layer (gait springs +
// sit-to-stand spring, before the blend).
double StaticTerm(const ctl::ParamSet& p, const ObjectiveTerms& terms, double rate_hz) {
  ctl::Controller c(rate_hz, p);
  ctl::ControllerInput in;
  ctl::ControllerOutput out;
  const double dt = 1.0 / rate_hz;
  for (int i = 0; i < 100; ++i) {
    in.t_us = 1000000 + static_cast<std::uint64_t>(i) * static_cast<std::uint64_t>(1e6 * dt);
    for (auto& t : in.thigh) {
      t.angle_rad = 0.0;
      t.accel_normal_mps2 = 0.0;
      t.t_sample_us = in.t_us;
      t.valid = true;
    }
    in.torso.angle_rad = 0.0;
    in.torso.accel_vertical_mps2 = 9.81;
    in.torso.t_sample_us = in.t_us;
    in.torso.valid = true;
    out = c.Tick(in, dt);
  }
  double z = 0.0;
  for (const auto& s : out.side) {
    const double tau = (terms.static_at_basis ? s.tau_gait + s.tau_sts_mod : s.tau_act) /
                       terms.static_scale_Nm_per_kg;
    z += tau * tau;
  }
  return z;
}

const char* ResultName(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached";
    case nlopt::MAXEVAL_REACHED:
      return "maxeval reached";
    case nlopt::MAXTIME_REACHED:
      return "maxtime reached";
    case nlopt::ROUNDOFF_LIMITED:
      return "roundoff limited";
    case nlopt::FORCED_STOP:
      return "forced stop";
    case nlopt::INVALID_ARGS:
      return "invalid arguments";
    case nlopt::OUT_OF_MEMORY:
      return "out of memory";
    case nlopt::FAILURE:
      return "failure";
    default:
      break;
  }
  return "unknown";
}

// One local BOBYQA run in normalised coordinates u in [0, 1]^n.
struct LocalRun {
  std::vector<double> u;
  double f = 0.0;
  int evals = 0;
  nlopt::result result = nlopt::FAILURE;
};

LocalRun RunLocal(const Objective& obj, const std::vector<FreeParam>& free, std::vector<double> u0,
                  int max_evals, double ftol_rel, double xtol_abs) {
  const std::size_t n = free.size();
  struct Ctx {
    const Objective* obj;
    const std::vector<FreeParam>* free;
    int evals = 0;
    bool non_finite = false;
    std::vector<double> bad_x;
  } ctx{&obj, &free, 0, false, {}};
  auto f = [](unsigned m, const double* u, double*, void* data) -> double {
    auto* c = static_cast<Ctx*>(data);
    std::vector<double> x(m);
    for (unsigned i = 0; i < m; ++i) {
      const auto& fp = (*c->free)[i];
      x[i] = fp.min + std::clamp(u[i], 0.0, 1.0) * (fp.max - fp.min);
    }
    ++c->evals;
    const double v = c->obj->AtValues(x).total;
    if (!std::isfinite(v)) {
      c->non_finite = true;
      c->bad_x = x;
      throw nlopt::forced_stop();
    }
    return v;
  };
  nlopt::opt opt(nlopt::LN_BOBYQA, static_cast<unsigned>(n));
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_min_objective(f, &ctx);
  opt.set_maxeval(max_evals);
  opt.set_ftol_rel(ftol_rel);
  opt.set_xtol_abs(xtol_abs);
  opt.set_initial_step(0.1);
  LocalRun r;
  r.u = std::move(u0);
  try {
    r.result = opt.optimize(r.u, r.f);
  } catch (const nlopt::roundoff_limited&) {
    r.result = nlopt::ROUNDOFF_LIMITED;  // r.u / r.f hold the best point found
  } catch (const nlopt::forced_stop&) {
    r.result = nlopt::FORCED_STOP;
  } catch (const std::exception& e) {
    throw FitError(std::string("NLopt LN_BOBYQA failed: ") + e.what());
  }
  r.evals = ctx.evals;
  if (ctx.non_finite) {
    std::string at;
    for (std::size_t i = 0; i < n; ++i)
      at += (i ? ", " : "") + free[i].name + " = " + Num(ctx.bad_x[i]);
    throw FitError("the objective is not finite at " + at +
                   " (non-finite data or a law output that is not a number)");
  }
  for (std::size_t i = 0; i < n; ++i) r.u[i] = std::clamp(r.u[i], 0.0, 1.0);
  return r;
}

}  // namespace

std::vector<FreeParam> GaitFreeParams() {
  return {Tied(ParamId::kGaitKExtLeft),  Tied(ParamId::kGaitThetaExtEqLeft),
          Tied(ParamId::kGaitKFlexLeft), Tied(ParamId::kGaitThetaFlexEqLeft),
          Tied(ParamId::kGaitWExt),      Tied(ParamId::kGaitPhiExt),
          Tied(ParamId::kGaitWFlex),     Tied(ParamId::kGaitPhiFlex)};
}

std::vector<FreeParam> StsFreeParams() {
  return {Tied(ParamId::kStsKLeft), Tied(ParamId::kStsWVel), Tied(ParamId::kStsPhiVel),
          Tied(ParamId::kStsWTorso), Tied(ParamId::kStsPhiTorso)};
}

std::vector<double> ValuesOf(const std::vector<FreeParam>& free, const ctl::ParamSet& p) {
  std::vector<double> x;
  x.reserve(free.size());
  for (const auto& f : free) x.push_back(p[f.ids.front()]);
  return x;
}

ctl::ParamSet WithValues(const std::vector<FreeParam>& free, const std::vector<double>& x,
                         ctl::ParamSet base) {
  for (std::size_t i = 0; i < free.size() && i < x.size(); ++i) {
    for (ParamId id : free[i].ids) base[id] = x[i];
  }
  return base;
}

std::string OptimizerName() {
  return "NLopt " + std::to_string(nlopt::version_major()) + "." +
         std::to_string(nlopt::version_minor()) + "." + std::to_string(nlopt::version_bugfix()) +
         " LN_BOBYQA";
}

void CheckProblem(const FitProblem& pr) {
  if (pr.free.empty()) throw FitInputError("no parameter to fit");
  if (pr.start.size() != pr.free.size())
    throw FitInputError("the start point has " + std::to_string(pr.start.size()) + " values for " +
                        std::to_string(pr.free.size()) + " free parameters");
  for (std::size_t i = 0; i < pr.free.size(); ++i) {
    const auto& f = pr.free[i];
    if (f.ids.empty()) throw FitInputError("free parameter '" + f.name + "' names no parameter");
    const auto& s = ctl::Spec(f.ids.front());
    const std::string unit(s.unit);
    if (!std::isfinite(f.min) || !std::isfinite(f.max) || !(f.min < f.max))
      throw FitInputError("bounds of '" + f.name + "' are empty or not finite: [" + Num(f.min) +
                          ", " + Num(f.max) + "] " + unit);
    if (f.min < s.min || f.max > s.max)
      throw FitInputError("bounds of '" + f.name + "' [" + Num(f.min) + ", " + Num(f.max) + "] " +
                          unit + " reach outside the parameter table's [" + Num(s.min) + ", " +
                          Num(s.max) + "] " + unit);
    const double x0 = pr.start[i];
    if (!std::isfinite(x0) || x0 < f.min || x0 > f.max)
      throw FitInputError("the start point " + f.name + " = " + Num(x0) + " " + unit +
                          " lies outside its bounds [" + Num(f.min) + ", " + Num(f.max) + "] " +
                          unit + "; widen the bounds or give another start (--start)");
  }
  if (pr.weights.size() != pr.activities.size())
    throw FitInputError(std::to_string(pr.weights.size()) + " weights for " +
                        std::to_string(pr.activities.size()) + " activities");
  double sum = 0.0;
  for (std::size_t a = 0; a < pr.weights.size(); ++a) {
    const double w = pr.weights[a];
    if (!std::isfinite(w) || w < 0.0)
      throw FitInputError("weight of '" + pr.activities[a].name + "' is " + Num(w) +
                          "; weights are finite and >= 0");
    if (w > 0.0 && pr.activities[a].synthetic)
      throw FitInputError("'" + pr.activities[a].name +
                          "' is synthetic: synthetic activities are never fitted");
    sum += w;
  }
  if (!(sum > 0.0)) throw FitInputError("every activity has weight 0: nothing to fit");
  if (!pr.magnitude_reference.empty() && pr.magnitude_reference.size() != pr.activities.size())
    throw FitInputError(std::to_string(pr.magnitude_reference.size()) +
                        " magnitude-reference flags for " + std::to_string(pr.activities.size()) +
                        " activities");
  const auto v = ctl::ValidateSet(WithValues(pr.free, pr.start, pr.base));
  if (!v.ok())
    throw FitInputError("the start set is invalid: '" + std::string(ctl::Spec(v.id).name) +
                        "' is " + std::string(ctl::ToString(v.error)));
}

Objective::Objective(const FitProblem& problem) : problem_(problem) {
  CheckProblem(problem_);
  double sum = 0.0;
  for (double w : problem_.weights) sum += w;
  const std::size_t n = problem_.activities.size();
  prepared_.resize(n);
  weight_.resize(n);
  magnitude_weight_.assign(n, 0.0);
  double ref_sum = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    weight_[a] = problem_.weights[a] / sum;
    if (weight_[a] > 0.0)
      prepared_[a] = ctl::PrepareActivity(problem_.activities[a], problem_.eval);
    const bool ref = problem_.magnitude_reference.empty()
                         ? problem_.activities[a].kind == ctl::ActivityKind::kGait
                         : problem_.magnitude_reference[a];
    if (ref && weight_[a] > 0.0) {
      magnitude_weight_[a] = weight_[a];
      ref_sum += weight_[a];
    }
  }
  for (double& w : magnitude_weight_) w = ref_sum > 0.0 ? w / ref_sum : 0.0;
  anchored_ = ref_sum > 0.0 && problem_.terms.magnitude > 0.0;
}

ObjectiveValue Objective::AtValues(const std::vector<double>& x) const {
  return At(WithValues(problem_.free, x, problem_.base));
}

ObjectiveValue Objective::At(const ctl::ParamSet& p) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ObjectiveValue v;
  const double loa = problem_.eval.loa;
  for (std::size_t a = 0; a < prepared_.size(); ++a) {
    if (weight_[a] <= 0.0) continue;
    const ctl::ActivityResult r = ctl::EvaluatePrepared(p, prepared_[a], problem_.eval);
    double err = 0.0, sign = 0.0, norm = 0.0, tau_sq = 0.0, tau_m = 0.0;
    for (std::size_t b = 0; b < r.bio_moment_Nm_per_kg.size(); ++b) {
      const double m = r.bio_moment_Nm_per_kg[b];
      const double tau = r.exo_torque_Nm_per_kg[b] / loa;
      if (!std::isfinite(m)) continue;  // no moment here (seated part of sit-to-stand)
      if (!std::isfinite(tau)) return {nan, nan, nan, nan, nan, nan};
      err += (tau - m) * (tau - m);
      tau_sq += tau * tau;
      tau_m += tau * m;
      sign += std::max(0.0, -tau * m);
      norm += m * m;
    }
    if (!(norm > 0.0)) return {nan, nan, nan, nan, nan, nan};
    if (magnitude_weight_[a] > 0.0) {
      // RMS of the law's own torque over the RMS of the moment, on the same bins; a
      // law that gives nothing costs as much as one 1000 times too weak. (The peak
      // extension ratio instead, the protocol's own measure, fitted worse: fast walking
      // 0.81-0.82 power SIM; app/design/FIT.md.)
      const double ratio = std::max(std::sqrt(tau_sq / norm), 1e-3);
      v.magnitude += magnitude_weight_[a] * std::log(ratio) * std::log(ratio);
    }
    // With the gain anchored on the reference activities, the others' torque error is
    // taken at their best scale, 1 - SIM_torque^2: their magnitude is what the one gain
    // gives them, so only their shape is theirs to fit.
    const bool shape_only = anchored_ && magnitude_weight_[a] <= 0.0;
    const double e =
        shape_only ? (tau_sq > 0.0 ? 1.0 - tau_m * tau_m / (tau_sq * norm) : 1.0) : err / norm;
    v.torque += weight_[a] * e;
    v.sign += weight_[a] * sign / norm;
    v.power += weight_[a] * (1.0 - r.sim_power);
  }
  v.static_torque = StaticTerm(p, problem_.terms, problem_.eval.rate_hz);
  const auto& t = problem_.terms;
  v.total = t.torque * v.torque + t.sign * v.sign + t.power * v.power + t.magnitude * v.magnitude +
            t.static_torque * v.static_torque;
  return v;
}

FitResult Fit(const FitProblem& problem, const OptimizerSettings& settings) {
  if (settings.starts < 1) throw FitInputError("at least one start is needed");
  if (settings.max_evals_per_start < 1 || settings.polish_max_evals < 1)
    throw FitInputError("evaluation budgets must be at least 1");
  const Objective obj(problem);
  const auto& free = problem.free;
  const std::size_t n = free.size();
  auto to_x = [&](const std::vector<double>& u) {
    std::vector<double> x(n);
    for (std::size_t i = 0; i < n; ++i) x[i] = free[i].min + u[i] * (free[i].max - free[i].min);
    return x;
  };
  std::vector<double> u_start(n);
  for (std::size_t i = 0; i < n; ++i)
    u_start[i] = (problem.start[i] - free[i].min) / (free[i].max - free[i].min);

  FitResult out;
  out.start_objective = obj.AtValues(problem.start);
  if (!std::isfinite(out.start_objective.total))
    throw FitError("the objective is not finite at the start point (non-finite data?)");

  // Exploration: the start point, then seeded uniform random points.
  SplitMix64 rng(settings.seed);
  std::size_t best = 0;
  std::vector<LocalRun> runs;
  for (int s = 0; s < settings.starts; ++s) {
    std::vector<double> u0 = u_start;
    if (s > 0) {
      for (auto& u : u0) u = rng.Uniform();
    }
    LocalRun r =
        RunLocal(obj, free, u0, settings.max_evals_per_start, settings.explore_ftol_rel, 1e-4);
    out.evaluations += r.evals;
    out.starts.push_back({to_x(u0), to_x(r.u), r.f, r.evals, ResultName(r.result)});
    runs.push_back(std::move(r));
    if (runs.back().f < runs[best].f) best = runs.size() - 1;
  }

  // Polish the best until it converges.
  LocalRun p = RunLocal(obj, free, runs[best].u, settings.polish_max_evals,
                        settings.polish_ftol_rel, settings.polish_xtol_abs);
  out.evaluations += p.evals;
  out.polish_stop = ResultName(p.result);
  const bool converged = p.result == nlopt::SUCCESS || p.result == nlopt::FTOL_REACHED ||
                         p.result == nlopt::XTOL_REACHED || p.result == nlopt::ROUNDOFF_LIMITED;
  if (!converged) {
    throw FitError("the optimiser did not converge: the polish stopped with '" + out.polish_stop +
                   "' after " + std::to_string(p.evals) + " evaluations (budget " +
                   std::to_string(settings.polish_max_evals) +
                   "); raise the budget (--max-evals) or narrow the bounds");
  }
  out.x = to_x(p.u);
  out.params = WithValues(free, out.x, problem.base);
  out.objective = obj.At(out.params);
  return out;
}

}  // namespace exotune::design
