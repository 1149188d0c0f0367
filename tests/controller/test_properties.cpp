// Properties over many random input sequences inside sensor ranges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "test_util.hpp"

namespace exotune::controller {
namespace {
using testing::kDt_s;

struct Walk {
  double x, lo, hi, step;
  double Next(std::mt19937& g) {
    std::normal_distribution<double> n(0.0, step);
    x = std::clamp(x + n(g), lo, hi);
    return x;
  }
};

class RandomSequences : public ::testing::TestWithParam<int> {};

TEST_P(RandomSequences, OutputFiniteBoundedSlewAndRampRespected) {
  std::mt19937 g(static_cast<unsigned>(GetParam()));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ParamSet p = ParamSet::Defaults();
  // Random but valid parameters too.
  for (std::size_t i = 0; i < kParamCount; ++i) {
    const auto& s = kParamTable[i];
    if (u(g) < 0.5) p.values[i] = s.min + u(g) * (s.max - s.min);
  }
  if (!(p[ParamId::kDescentThighMin] < p[ParamId::kDescentThighMax]))
    std::swap(p[ParamId::kDescentThighMin], p[ParamId::kDescentThighMax]);
  if (!ValidateSet(p).ok()) p[ParamId::kDescentThighMax] = 1.2;
  ASSERT_TRUE(ValidateSet(p).ok());
  Controller c(250.0, p);
  c.SetBodyMass(40.0 + 100.0 * u(g));
  Walk tl{0.0, -0.6, 1.7, 0.02}, tr{0.0, -0.6, 1.7, 0.02}, to{0.0, -0.4, 0.9, 0.01};
  Walk al{0.0, -80, 80, 8.0}, ar{0.0, -80, 80, 8.0}, av{9.81, -20, 40, 3.0};
  const double limit = p[ParamId::kOutTorqueLimit];
  const double slew = p[ParamId::kOutSlewLimit];
  const double fault_slew = std::max(slew, limit / p[ParamId::kSafetyFaultRamp]);
  const double loa_rate = p[ParamId::kOutLoaRateMax];
  std::array<double, 2> prev{};
  double prev_loa = 0.0;
  Fault prev_fault = Fault::kNone;
  const int nan_at = 1000 + int(u(g) * 800);
  // Every channel and kind is covered across the 40 seeds (seed % 6, seed / 6 % 3).
  const int nan_channel = GetParam() % 6;
  const int nan_kind = (GetParam() / 6) % 3;
  int faulted_ticks = 0;
  for (int k = 0; k < 2500; ++k) {
    if (k % 300 == 0) c.RequestLoa(u(g), 0.01 + u(g));
    auto in =
        testing::MakeInput(tl.Next(g), tr.Next(g), to.Next(g), 1000000 + std::uint64_t(k) * 4000);
    in.heel_strike = {-1, -1};
    in.thigh[0].accel_normal_mps2 = al.Next(g);
    in.thigh[1].accel_normal_mps2 = ar.Next(g);
    in.torso.accel_vertical_mps2 = av.Next(g);
    if (k >= nan_at && k < nan_at + 3) {
      // NaN or an infinity in any one sensor channel, for a few ticks (a glitch), then
      // finite again: the fault stays latched.
      const double bad = nan_kind == 0   ? std::nan("")
                         : nan_kind == 1 ? std::numeric_limits<double>::infinity()
                                         : -std::numeric_limits<double>::infinity();
      switch (nan_channel) {
        case 0:
          in.thigh[0].angle_rad = bad;
          break;
        case 1:
          in.thigh[1].angle_rad = bad;
          break;
        case 2:
          in.torso.angle_rad = bad;
          break;
        case 3:
          in.thigh[0].accel_normal_mps2 = bad;
          break;
        case 4:
          in.thigh[1].accel_normal_mps2 = bad;
          break;
        default:
          in.torso.accel_vertical_mps2 = bad;
          break;
      }
    }
    const auto o = c.Tick(in, kDt_s);
    for (std::size_t i = 0; i < 2; ++i) {
      const double t = o.side[i].tau_cmd_Nm;
      ASSERT_TRUE(std::isfinite(t)) << "tick " << k;
      ASSERT_LE(std::abs(t), limit + 1e-9) << "tick " << k;
      const double allowed = (o.fault == Fault::kNone ? slew : fault_slew) * kDt_s;
      ASSERT_LE(std::abs(t - prev[i]), allowed + 1e-9)
          << "tick " << k << " side " << i << " fault " << int(o.fault) << " limit "
          << int(o.side[i].limit) << " filtered " << o.side[i].tau_filtered_Nm << " lim " << limit
          << " gain " << o.fault_gain << " scaled " << o.side[i].tau_scaled_Nm << " nan_at "
          << nan_at << " ramp " << p[ParamId::kSafetyFaultRamp];
      prev[i] = t;
    }
    ASSERT_LE(std::abs(o.loa - prev_loa), loa_rate * kDt_s + 1e-12) << "tick " << k;
    prev_loa = o.loa;
    if (k >= nan_at) {
      ASSERT_EQ(o.fault, Fault::kNonFiniteInput)
          << "channel " << nan_channel << " kind " << nan_kind;
      ++faulted_ticks;
      if (faulted_ticks > int(p[ParamId::kSafetyFaultRamp] / kDt_s) + 1) {
        ASSERT_EQ(o.side[0].tau_cmd_Nm, 0.0);
        ASSERT_EQ(o.side[1].tau_cmd_Nm, 0.0);
      }
    } else {
      ASSERT_EQ(o.fault, Fault::kNone) << "tick " << k;
    }
    prev_fault = o.fault;
  }
  (void)prev_fault;
}

INSTANTIATE_TEST_SUITE_P(Seeds, RandomSequences, ::testing::Range(1, 41));

}  // namespace
}  // namespace exotune::controller
