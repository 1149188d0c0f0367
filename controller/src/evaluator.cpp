// In-silico evaluator (DESIGN.md section 4; README "In-silico evaluator").
//
// Cyclic activities are played as `strides` identical cycles built from the
// phase-normalised mean curve (left = ipsilateral columns, right = contralateral
// columns), interpolated with a Catmull-Rom spline at the loop rate. Single
// movements (sit-to-stand) are played once between holds of the first and last
// posture. The IMU signals the heel-strike detector needs are synthesised:
//   thigh normal specific force = r * thigh'' + g sin(thigh) + strike transient + noise
//   pelvis vertical specific force = g + strike transient + noise
// with a strike transient A exp(-t/10 ms) sin(2 pi 30 Hz t) whose amplitude depends
// on the activity (level walking and ascent: a sharp thigh spike; descent: a soft
// forefoot landing with a weak thigh spike and a pelvis deceleration).
#include "exotune/controller/evaluator.hpp"

#include <algorithm>
#include <cmath>

namespace exotune::controller {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.81;
constexpr double kThighImuRadius_m = 0.25;  // IMU below the hip along the thigh
constexpr double kHoldBefore_s = 1.5;       // single movements: posture held before
constexpr double kHoldAfter_s = 1.0;        // ... and after
constexpr double kMatchBefore_s = 0.05;     // a detection up to 50 ms early ...
constexpr double kMatchAfter_s = 0.10;      // ... or 100 ms late matches a true strike

struct StrikeModel {
  double thigh_mps2;   // transient amplitude at the striking thigh
  double pelvis_mps2;  // transient amplitude at the pelvis
};

StrikeModel StrikeFor(const NormativeActivity& a) {
  if (a.kind == ActivityKind::kDescent) return {10.0, 15.0};
  if (a.name.find("ascent") != std::string::npos) return {30.0, 5.0};
  return {40.0, 5.0};
}

// Catmull-Rom through samples v at uniform phases; cyclic wraps, else clamps.
double Interp(const std::vector<double>& v, double ph, bool cyclic) {
  const std::size_t n = v.size();
  if (cyclic) {
    const std::size_t m = n - 1;  // first and last rows are the same point
    double x = ph - std::floor(ph);
    x *= double(m);
    const auto k = static_cast<std::size_t>(x);
    const double t = x - double(k);
    const double p0 = v[(k + m - 1) % m], p1 = v[k % m], p2 = v[(k + 1) % m], p3 = v[(k + 2) % m];
    return 0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t +
                  (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
  }
  const double x = std::clamp(ph, 0.0, 1.0) * double(n - 1);
  const auto k = std::min(static_cast<std::size_t>(x), n - 2);
  const double t = x - double(k);
  auto at = [&](std::ptrdiff_t i) {
    return v[static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(i, 0, std::ptrdiff_t(n) - 1))];
  };
  const auto ki = static_cast<std::ptrdiff_t>(k);
  const double p0 = at(ki - 1), p1 = at(ki), p2 = at(ki + 1), p3 = at(ki + 2);
  return 0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t +
                (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
}

// Linear interpolation that keeps NaN where either neighbour is NaN (moments).
double InterpLinear(const std::vector<double>& v, double ph, bool cyclic) {
  const std::size_t n = v.size();
  double x = cyclic ? ph - std::floor(ph) : std::clamp(ph, 0.0, 1.0);
  x *= double(n - 1);
  const auto k = std::min(static_cast<std::size_t>(x), n - 2);
  const double t = x - double(k);
  return v[k] * (1.0 - t) + v[k + 1] * t;
}

// Small deterministic Gaussian noise (xorshift64* + Box-Muller): no <random> state
// differences between standard libraries, so results are the same everywhere.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : s_(seed * 2685821657736338717ull + 1) {}
  double Gauss() {
    const double u1 = (double(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    const double u2 = (double(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::uint64_t Next() {
    s_ ^= s_ >> 12;
    s_ ^= s_ << 25;
    s_ ^= s_ >> 27;
    return s_ * 2685821657736338717ull;
  }
  std::uint64_t s_;
};

double Transient(double since_s, double amplitude) {
  if (since_s < 0.0 || since_s > 0.12) return 0.0;
  return amplitude * std::exp(-since_s / 0.010) * std::sin(2.0 * kPi * 30.0 * since_s);
}

bool IsSingle(ActivityKind k) {
  return k == ActivityKind::kSitToStand || k == ActivityKind::kStandToSit;
}

}  // namespace

std::string_view ToString(ActivityKind k) {
  switch (k) {
    case ActivityKind::kGait:
      return "gait";
    case ActivityKind::kDescent:
      return "descent";
    case ActivityKind::kSitToStand:
      return "sit-to-stand";
    case ActivityKind::kStandToSit:
      return "stand-to-sit";
  }
  return "unknown";
}

double CosineSimilarity(const std::vector<double>& a, const std::vector<double>& b) {
  double ab = 0.0, aa = 0.0, bb = 0.0;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(b[i])) continue;
    ab += a[i] * b[i];
    aa += a[i] * a[i];
    bb += b[i] * b[i];
  }
  if (aa <= 0.0 || bb <= 0.0) return 0.0;
  return ab / std::sqrt(aa * bb);
}

PreparedActivity PrepareActivity(const NormativeActivity& a, const EvalOptions& o) {
  PreparedActivity p;
  p.name = a.name;
  p.kind = a.kind;
  p.synthetic = a.synthetic;
  p.rate_hz = o.rate_hz;
  const bool single = IsSingle(a.kind);
  const double dt = 1.0 / o.rate_hz;
  const double T = a.cycle_time_s;
  const int strides = std::max(o.strides, o.warmup_strides + 1);
  const double total_s = single ? kHoldBefore_s + T + kHoldAfter_s : strides * T;
  const auto n = static_cast<std::size_t>(std::floor(total_s * o.rate_hz));
  const StrikeModel strike = StrikeFor(a);
  Noise noise(o.seed);

  // Phase of the movement at time t (cyclic: stride phase; single: 0..1 inside the
  // movement, clamped in the holds).
  auto phase_at = [&](double t) {
    if (!single) return t / T;
    return std::clamp((t - kHoldBefore_s) / T, 0.0, 1.0);
  };
  auto thigh_at = [&](int side, double t) {
    return Interp(side == 0 ? a.thigh_rad : a.thigh_contra_rad, phase_at(t), !single);
  };
  auto torso_at = [&](double t) { return Interp(a.torso_rad, phase_at(t), !single); };

  // True heel strikes: left at phase 0 of every stride, right at the contralateral
  // strike phase (cyclic activities only).
  std::vector<double> strikes[2];
  if (!single) {
    for (int k = 0; k <= strides; ++k) {
      strikes[0].push_back(k * T);
      strikes[1].push_back((k + a.contra_strike_phase) * T);
    }
  }
  const double eval_start_s = single ? 0.0 : o.warmup_strides * T;
  p.first_evaluated = static_cast<std::size_t>(std::ceil(eval_start_s * o.rate_hz));
  p.evaluated_cycles = single ? 1.0 : double(strides - o.warmup_strides);
  for (int s = 0; s < 2; ++s) {
    for (double ts : strikes[s]) {
      if (ts >= eval_start_s + kMatchBefore_s && ts < total_s - kMatchAfter_s)
        p.hs_true_s[s].push_back(ts);
    }
  }

  p.inputs.resize(n);
  p.phase.resize(n);
  p.hip_vel_rad_s.resize(n);
  p.moment_Nm_per_kg.resize(n);
  std::size_t next_strike[2] = {0, 0};
  double last_strike[2] = {-1e9, -1e9};
  for (std::size_t i = 0; i < n; ++i) {
    const double t = double(i) * dt;
    ControllerInput& in = p.inputs[i];
    in.t_us = static_cast<std::uint64_t>(std::llround(t * 1e6)) + 1000000;
    double last_any = -1e9;
    for (int s = 0; s < 2; ++s) {
      while (next_strike[s] < strikes[s].size() && strikes[s][next_strike[s]] <= t) {
        last_strike[s] = strikes[s][next_strike[s]++];
      }
      last_any = std::max(last_any, last_strike[s]);
      const double th = thigh_at(s, t);
      const double th_acc = (thigh_at(s, t + dt) - 2.0 * th + thigh_at(s, t - dt)) / (dt * dt);
      auto& ts = in.thigh[static_cast<std::size_t>(s)];
      ts.angle_rad = th;
      ts.accel_normal_mps2 = kThighImuRadius_m * th_acc + kG * std::sin(th) +
                             Transient(t - last_strike[s], strike.thigh_mps2) +
                             (o.imu_noise ? noise.Gauss() : 0.0);
      ts.t_sample_us = in.t_us;
      ts.valid = true;
    }
    in.torso.angle_rad = torso_at(t);
    in.torso.accel_vertical_mps2 = kG + Transient(t - last_any, strike.pelvis_mps2) +
                                   (o.imu_noise ? 0.5 * noise.Gauss() : 0.0);
    in.torso.t_sample_us = in.t_us;
    in.torso.valid = true;

    // Truth for the comparison: left hip velocity (central difference of the played
    // hip angle) and the normative moment.
    const double hip_next = thigh_at(0, t + dt) + torso_at(t + dt);
    const double hip_prev = thigh_at(0, t - dt) + torso_at(t - dt);
    p.hip_vel_rad_s[i] = (hip_next - hip_prev) / (2.0 * dt);
    const double ph = phase_at(t);
    p.moment_Nm_per_kg[i] = InterpLinear(a.moment_Nm_per_kg, ph, !single);
    const bool inside =
        single ? (t >= kHoldBefore_s && t <= kHoldBefore_s + T) : i >= p.first_evaluated;
    p.phase[i] = inside ? ph - std::floor(ph) : std::nan("");
    if (single && inside && t >= kHoldBefore_s + T - 0.5 * dt) p.phase[i] = 1.0 - 1e-9;
  }
  return p;
}

ActivityResult EvaluatePrepared(const ParamSet& params, const PreparedActivity& p,
                                const EvalOptions& o) {
  ActivityResult r;
  r.name = p.name;
  r.kind = p.kind;
  r.synthetic = p.synthetic;
  const int bins = std::max(o.bins, 10);
  Controller c(p.rate_hz, params);
  c.SetBodyMass(o.body_mass_kg);
  // Reach the evaluation's level of assistance at the fastest ramp the table allows
  // (during the warm-up); output.loa_rate_max does not otherwise affect the law.
  ParamSet fast = params;
  fast[ParamId::kOutLoaRateMax] = Spec(ParamId::kOutLoaRateMax).max;
  c.SetParams(fast);
  c.RequestLoa(o.loa, Spec(ParamId::kOutLoaRateMax).max);
  const double dt = 1.0 / p.rate_hz;
  std::vector<double> sum_tau(static_cast<std::size_t>(bins), 0.0);
  std::vector<double> sum_pow(sum_tau.size(), 0.0), sum_m(sum_tau.size(), 0.0),
      sum_pm(sum_tau.size(), 0.0);
  std::vector<int> cnt(sum_tau.size(), 0), cnt_m(sum_tau.size(), 0);
  double w_exo_pos = 0.0, w_exo_neg = 0.0, w_norm_pos = 0.0, w_bio_pos = 0.0;
  std::vector<double> detected[2];
  const std::size_t n = p.inputs.size();
  for (std::size_t i = 0; i < n; ++i) {
    const ControllerOutput out = c.Tick(p.inputs[i], dt);
    for (int s = 0; s < 2; ++s) {
      if (out.side[static_cast<std::size_t>(s)].heel_strike && i >= p.first_evaluated)
        detected[s].push_back(double(i) * dt);
    }
    const double ph = p.phase[i];
    if (std::isnan(ph)) continue;
    const double tau = out.side[0].tau_cmd_Nm / o.body_mass_kg;  // N·m/kg
    const double w = p.hip_vel_rad_s[i];
    const double m = p.moment_Nm_per_kg[i];
    const double pow_exo = tau * w;
    r.peak_extension_Nm = std::max(r.peak_extension_Nm, -out.side[0].tau_cmd_Nm);
    r.peak_flexion_Nm = std::max(r.peak_flexion_Nm, out.side[0].tau_cmd_Nm);
    const auto b = static_cast<std::size_t>(std::min(int(ph * bins), bins - 1));
    sum_tau[b] += tau;
    sum_pow[b] += pow_exo;
    ++cnt[b];
    if (std::isfinite(m)) {
      sum_m[b] += m;
      sum_pm[b] += m * w;
      ++cnt_m[b];
      w_exo_pos += std::max(0.0, pow_exo) * dt;
      w_exo_neg += std::min(0.0, pow_exo) * dt;
      w_norm_pos += std::max(0.0, m * w) * dt;
      w_bio_pos += std::max(0.0, (m - tau) * w) * dt;
    }
  }
  r.phase.resize(sum_tau.size());
  r.exo_torque_Nm_per_kg.resize(sum_tau.size());
  r.exo_power_W_per_kg.resize(sum_tau.size());
  r.bio_moment_Nm_per_kg.resize(sum_tau.size());
  r.bio_power_W_per_kg.resize(sum_tau.size());
  for (std::size_t b = 0; b < sum_tau.size(); ++b) {
    r.phase[b] = (double(b) + 0.5) / bins;
    const bool has_m = cnt_m[b] > 0;
    r.exo_torque_Nm_per_kg[b] = cnt[b] ? sum_tau[b] / cnt[b] : std::nan("");
    r.exo_power_W_per_kg[b] = cnt[b] ? sum_pow[b] / cnt[b] : std::nan("");
    r.bio_moment_Nm_per_kg[b] = has_m ? sum_m[b] / cnt_m[b] : std::nan("");
    r.bio_power_W_per_kg[b] = has_m ? sum_pm[b] / cnt_m[b] : std::nan("");
  }
  r.sim_power = CosineSimilarity(r.exo_power_W_per_kg, r.bio_power_W_per_kg);
  r.sim_torque = CosineSimilarity(r.exo_torque_Nm_per_kg, r.bio_moment_Nm_per_kg);
  r.exo_positive_work_J_per_kg = w_exo_pos / p.evaluated_cycles;
  r.exo_negative_work_J_per_kg = w_exo_neg / p.evaluated_cycles;
  r.bio_positive_work_reduction_pct =
      w_norm_pos > 0.0 ? 100.0 * (w_norm_pos - w_bio_pos) / w_norm_pos : 0.0;

  // Heel strikes: each true strike matches the first unmatched detection on its side
  // from 50 ms before to 100 ms after it.
  double err_sum = 0.0;
  for (int s = 0; s < 2; ++s) {
    std::vector<bool> used(detected[s].size(), false);
    for (double ts : p.hs_true_s[s]) {
      ++r.hs_true;
      for (std::size_t k = 0; k < detected[s].size(); ++k) {
        const double e = detected[s][k] - ts;
        if (!used[k] && e >= -kMatchBefore_s && e <= kMatchAfter_s) {
          used[k] = true;
          ++r.hs_detected;
          err_sum += std::abs(e);
          break;
        }
      }
    }
    for (bool u : used) r.hs_false += u ? 0 : 1;
  }
  if (r.hs_true > 0) {
    r.hs_detection_rate = double(r.hs_detected) / r.hs_true;
    r.hs_timing_error_ms = r.hs_detected > 0 ? 1000.0 * err_sum / r.hs_detected : std::nan("");
  }
  return r;
}

ActivityResult EvaluateActivity(const ParamSet& params, const NormativeActivity& a,
                                const EvalOptions& o) {
  return EvaluatePrepared(params, PrepareActivity(a, o), o);
}

std::vector<ActivityResult> Evaluate(const ParamSet& params,
                                     const std::vector<NormativeActivity>& activities,
                                     const EvalOptions& o) {
  std::vector<ActivityResult> out;
  out.reserve(activities.size());
  for (const auto& a : activities) out.push_back(EvaluateActivity(params, a, o));
  return out;
}

}  // namespace exotune::controller
