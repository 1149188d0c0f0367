#include "replay_compare.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace exotune::replay {

SideSummary SummarizeSide(std::span<const double> tau_Nm, std::span<const double> vel_rad_s,
                          std::span<const std::uint8_t> heel_strike, double dt_s) {
  SideSummary s;
  const std::size_t n = std::min({tau_Nm.size(), vel_rad_s.size(), heel_strike.size()});
  double stride_pos = 0.0, stride_neg = 0.0, sum_pos = 0.0, sum_neg = 0.0;
  bool in_stride = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (heel_strike[i]) {
      if (in_stride) {
        sum_pos += stride_pos;
        sum_neg += stride_neg;
        ++s.strides;
      }
      in_stride = true;
      stride_pos = stride_neg = 0.0;
    }
    const double tau = tau_Nm[i];
    s.peak_ext_Nm = std::min(s.peak_ext_Nm, tau);
    s.peak_flex_Nm = std::max(s.peak_flex_Nm, tau);
    const double work = tau * vel_rad_s[i] * dt_s;
    if (work > 0.0) {
      s.pos_work_J += work;
      stride_pos += work;
    } else {
      s.neg_work_J += work;
      stride_neg += work;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.pos_work_J_per_stride = s.strides > 0 ? sum_pos / static_cast<double>(s.strides) : nan;
  s.neg_work_J_per_stride = s.strides > 0 ? sum_neg / static_cast<double>(s.strides) : nan;
  return s;
}

double CosineSimilarity(std::span<const double> a, std::span<const double> b) {
  const std::size_t n = std::min(a.size(), b.size());
  double ab = 0.0, aa = 0.0, bb = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    ab += a[i] * b[i];
    aa += a[i] * a[i];
    bb += b[i] * b[i];
  }
  if (aa == 0.0 || bb == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return ab / std::sqrt(aa * bb);
}

Column<double> PowerVelocity(const InputLog& log, std::size_t side) {
  if (log.has_hip_vel(side)) return log.hip_vel_rad_s[side];
  const std::size_t n = log.rows;
  Column<double> v(n, 0.0);
  if (n < 2) return v;
  auto hip = [&](std::size_t i) { return log.thigh_rad[side][i] + log.torso_rad[i]; };
  const double dt = log.mean_step_s;
  v[0] = (hip(1) - hip(0)) / dt;
  v[n - 1] = (hip(n - 1) - hip(n - 2)) / dt;
  for (std::size_t i = 1; i + 1 < n; ++i) v[i] = (hip(i + 1) - hip(i - 1)) / (2.0 * dt);
  return v;
}

}  // namespace exotune::replay
