// Comparing two profiles on one log (replay --compare): per side, the peak extension and
// flexion torque, the exo's positive and negative work per stride, and the cosine
// similarity of the two commanded-torque traces.
//
// Power is the commanded torque times the hip velocity. The velocity is the same for
// both profiles (it must not depend on a profile's filter settings): the log's
// hip_vel_* column when present, else the central difference of the hip angle
// (thigh + torso), one-sided at the ends. Work is the rectangle-rule integral of the
// positive (or negative) part of the power. A stride runs from one heel strike of that
// side to the next; the per-stride figures are means over complete strides (NaN when
// there are none).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "replay_input.hpp"

namespace exotune::replay {

struct SideSummary {
  double peak_ext_Nm = 0.0;            // most negative commanded torque (<= 0; extension)
  double peak_flex_Nm = 0.0;           // most positive commanded torque (>= 0; flexion)
  std::size_t strides = 0;             // complete strides
  double pos_work_J_per_stride = 0.0;  // mean over strides of the positive work
  double neg_work_J_per_stride = 0.0;  // mean over strides of the negative work (<= 0)
  double pos_work_J = 0.0;             // positive work over the whole log
  double neg_work_J = 0.0;             // negative work over the whole log (<= 0)
};

// tau_Nm, vel_rad_s, heel_strike: one value per tick, same length; dt_s: the tick.
SideSummary SummarizeSide(std::span<const double> tau_Nm, std::span<const double> vel_rad_s,
                          std::span<const std::uint8_t> heel_strike, double dt_s);

// sum(a b) / sqrt(sum(a^2) sum(b^2)); NaN when either trace is all zero.
double CosineSimilarity(std::span<const double> a, std::span<const double> b);

// The hip velocity used for power on one side (see above) [rad/s].
Column<double> PowerVelocity(const InputLog& log, std::size_t side);

}  // namespace exotune::replay
