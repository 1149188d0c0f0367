// The compare summary on hand-made traces with answers worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "replay_compare.hpp"
#include "replay_input.hpp"
#include "replay_test_util.hpp"

namespace exotune::replay {
namespace {

TEST(ReplayCompare, PeaksAndWorkPerStrideOfAHandMadeTrace) {
  // Two strides of four ticks (strikes at 0, 4, 8), dt 0.5 s, velocity 1 rad/s:
  // each stride has +1 N·m for 1 s (+1 J) and -2 N·m for 1 s (-2 J). The tick at 8
  // starts a third stride that never ends, so it does not count per stride.
  const std::vector<double> tau = {1, 1, -2, -2, 1, 1, -2, -2, 3};
  const std::vector<double> vel(9, 1.0);
  const std::vector<std::uint8_t> hs = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const auto s = SummarizeSide(tau, vel, hs, 0.5);
  EXPECT_EQ(s.strides, 2u);
  EXPECT_DOUBLE_EQ(s.peak_ext_Nm, -2.0);
  EXPECT_DOUBLE_EQ(s.peak_flex_Nm, 3.0);
  EXPECT_DOUBLE_EQ(s.pos_work_J_per_stride, 1.0);
  EXPECT_DOUBLE_EQ(s.neg_work_J_per_stride, -2.0);
  EXPECT_DOUBLE_EQ(s.pos_work_J, 3.5);  // 1 + 1 + 1.5 (the last tick)
  EXPECT_DOUBLE_EQ(s.neg_work_J, -4.0);
}

TEST(ReplayCompare, PowerSignFollowsTheVelocity) {
  // Extension torque while the hip extends (negative velocity) is positive work.
  const std::vector<double> tau = {-2, -2, -2, -2};
  const std::vector<double> vel = {-1, -1, 1, 1};
  const std::vector<std::uint8_t> hs = {1, 0, 1, 0};
  const auto s = SummarizeSide(tau, vel, hs, 0.25);
  EXPECT_EQ(s.strides, 1u);
  EXPECT_DOUBLE_EQ(s.pos_work_J_per_stride, 1.0);
  EXPECT_DOUBLE_EQ(s.neg_work_J_per_stride, 0.0);
  EXPECT_DOUBLE_EQ(s.neg_work_J, -1.0);
}

TEST(ReplayCompare, NoCompleteStrideGivesNanPerStride) {
  const std::vector<double> tau = {1, 2, 3};
  const std::vector<double> vel = {1, 1, 1};
  const std::vector<std::uint8_t> hs = {0, 1, 0};
  const auto s = SummarizeSide(tau, vel, hs, 0.1);
  EXPECT_EQ(s.strides, 0u);
  EXPECT_TRUE(std::isnan(s.pos_work_J_per_stride));
  EXPECT_TRUE(std::isnan(s.neg_work_J_per_stride));
  EXPECT_NEAR(s.pos_work_J, 0.6, 1e-15);
}

TEST(ReplayCompare, CosineSimilarityOfKnownPairs) {
  const std::vector<double> a = {1, 2, 3};
  const std::vector<double> twice = {2, 4, 6};
  const std::vector<double> minus = {-1, -2, -3};
  const std::vector<double> ortho = {3, 0, -1};
  const std::vector<double> zero = {0, 0, 0};
  EXPECT_NEAR(CosineSimilarity(a, twice), 1.0, 1e-15);
  EXPECT_NEAR(CosineSimilarity(a, minus), -1.0, 1e-15);
  EXPECT_NEAR(CosineSimilarity(a, ortho), 0.0, 1e-15);
  EXPECT_TRUE(std::isnan(CosineSimilarity(a, zero)));
}

TEST(ReplayCompare, PowerVelocityIsTheLogsOrTheHipAnglesCentralDifference) {
  // Hip = thigh + torso = 2 t + 0.1 t^2: central difference is exact for a parabola.
  std::string text = "time_s,thigh_l_rad,thigh_r_rad,torso_rad,heel_strike_l,heel_strike_r\n";
  for (int i = 0; i < 5; ++i) {
    const double t = i * 0.5;
    text += test::Num(t) + "," + test::Num(2 * t) + ",0," + test::Num(0.1 * t * t) + ",0,0\n";
  }
  const auto log = ParseInputLog(text, "p.csv", {});
  const auto v = PowerVelocity(log, 0);
  ASSERT_EQ(v.size(), 5u);
  EXPECT_NEAR(v[1], 2.0 + 0.2 * 0.5, 1e-12);
  EXPECT_NEAR(v[3], 2.0 + 0.2 * 1.5, 1e-12);
  EXPECT_NEAR(v[0], (2 * 0.5 + 0.1 * 0.25) / 0.5, 1e-12);   // one-sided at the ends
  EXPECT_NEAR(PowerVelocity(log, 1)[2], 0.2 * 1.0, 1e-12);  // right: torso only

  std::string given =
      "time_s,thigh_l_rad,thigh_r_rad,torso_rad,heel_strike_l,heel_strike_r,"
      "hip_vel_l_rad_s\n0,0,0,0,0,0,7\n0.5,0,0,0,0,0,-3\n";
  const auto v2 = PowerVelocity(ParseInputLog(given, "g.csv", {}), 0);
  EXPECT_EQ(v2[0], 7.0);
  EXPECT_EQ(v2[1], -3.0);
}

}  // namespace
}  // namespace exotune::replay
