// Scenario files and the normative-data player.
#include "runtime/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace exotune::runtime {
namespace {

const std::string kNormative = std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";

std::string ErrorOf(const std::string& text) {
  try {
    Scenario::FromText(text, kNormative, "sc.txt");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, ParsesActivitiesFaultsAndSettings) {
  const Scenario s = Scenario::FromText(
      "# demo\nseed 4\nmass 80\nstand 2  # quiet\nwalk fast 10\nstairs down 5\nsit 3\n"
      "sit_to_stand\nat 3.5 motor_error left 0.2 7\nat 1 can_down 0.1\nat 2 can_passive 1.5\n"
      "repeat\n",
      kNormative);
  ASSERT_EQ(s.segments().size(), 5u);
  EXPECT_EQ(s.segments()[1].label, "walk fast");
  EXPECT_EQ(s.seed(), 4u);
  EXPECT_DOUBLE_EQ(s.mass_kg(), 80.0);
  EXPECT_TRUE(s.repeat());
  ASSERT_EQ(s.faults().size(), 3u);
  EXPECT_EQ(s.faults()[0].kind, FaultKind::kMotorError);
  EXPECT_EQ(s.faults()[0].code, 7);
  EXPECT_DOUBLE_EQ(s.faults()[0].duration_s, 0.2);
  EXPECT_EQ(s.faults()[1].kind, FaultKind::kCanDown);
  EXPECT_EQ(s.faults()[2].kind, FaultKind::kCanPassive);
  EXPECT_DOUBLE_EQ(s.faults()[2].duration_s, 1.5);
  EXPECT_GT(s.duration_s(), 20.0 + 1.0);  // sit_to_stand adds its own duration
}

TEST(Scenario, ParsesTheBusAndCorruptionFaultsWithTheirDefaults) {
  const Scenario s = Scenario::FromText(
      "stand 2\nat 1 can_bus_off 0.05\nat 1 can_reply_corrupt right 1\n"
      "at 1 can_reply_corrupt left 1 5\nat 1 can_stranger\nat 1 can_stranger 2 9\n"
      "at 1 imu_corrupt torso\nat 1 imu_corrupt left 1 3\n",
      kNormative);
  ASSERT_EQ(s.faults().size(), 7u);
  EXPECT_EQ(s.faults()[0].kind, FaultKind::kCanBusOff);
  EXPECT_DOUBLE_EQ(s.faults()[0].duration_s, 0.05);
  EXPECT_EQ(s.faults()[1].kind, FaultKind::kCanReplyCorrupt);
  EXPECT_EQ(s.faults()[1].target, 1);
  EXPECT_EQ(s.faults()[1].code, 2) << "one reply in 2 by default";
  EXPECT_EQ(s.faults()[2].code, 5);
  EXPECT_EQ(s.faults()[3].kind, FaultKind::kCanStranger);
  EXPECT_EQ(s.faults()[3].code, 3) << "motor ID 3 by default";
  EXPECT_EQ(s.faults()[4].code, 9);
  EXPECT_EQ(s.faults()[5].code, 1) << "every packet by default";
  EXPECT_EQ(s.faults()[6].code, 3);
  EXPECT_NE(ErrorOf("stand 1\nat 1 imu_corrupt left 1 0\n").find("1..1000"), std::string::npos);
  EXPECT_NE(ErrorOf("stand 1\nat 1 can_reply_corrupt left 1 2.5\n").find("1..1000"),
            std::string::npos);
  EXPECT_NE(ErrorOf("stand 1\nat 1 can_stranger 1 256\n").find("0..255"), std::string::npos);
  EXPECT_NE(ErrorOf("stand 1\nat 1 can_bus_off 1 2\n").find("unexpected"), std::string::npos);
}

TEST(Scenario, ErrorsNameTheLine) {
  EXPECT_NE(ErrorOf("stand 2\nwalk sideways 3\n").find("sc.txt:2"), std::string::npos);
  EXPECT_NE(ErrorOf("stand -1\n").find("sc.txt:1"), std::string::npos);
  EXPECT_NE(ErrorOf("stand x\n").find("not a number"), std::string::npos);
  EXPECT_NE(ErrorOf("jump 3\n").find("unknown activity"), std::string::npos);
  EXPECT_NE(ErrorOf("stand 1\nat 1 imu_dropout knee 1\n").find("sc.txt:2"), std::string::npos);
  EXPECT_NE(ErrorOf("stand 1\nat 1 explode left\n").find("unknown kind"), std::string::npos);
  EXPECT_NE(ErrorOf("repeat\nstand 1\n").find("last line"), std::string::npos);
  EXPECT_NE(ErrorOf("# nothing\n").find("no activities"), std::string::npos);
  EXPECT_NE(ErrorOf("stand 1\nat 1 can_reply_loss torso 1\n").find("left or right"),
            std::string::npos);
}

TEST(Scenario, KinematicsAreContinuousAcrossActivities) {
  const Scenario s = Scenario::FromText(Scenario::DefaultText(), kNormative);
  const double dt = 0.004;
  BodyState prev = s.At(0.0);
  double max_step = 0.0;
  for (double t = dt; t < 2 * s.duration_s(); t += dt) {  // twice: through the repeat
    const BodyState b = s.At(t);
    for (int k = 0; k < 2; ++k)
      max_step = std::max(max_step,
                          std::abs(b.thigh_rad[std::size_t(k)] - prev.thigh_rad[std::size_t(k)]));
    max_step = std::max(max_step, std::abs(b.torso_rad - prev.torso_rad));
    prev = b;
  }
  // Fast walking moves a thigh ~0.02 rad in 4 ms; a jump would be far more.
  EXPECT_LT(max_step, 0.04);
}

TEST(Scenario, StridesVaryButFollowTheNormativeCurve) {
  const Scenario s = Scenario::FromText("walk natural 30\n", kNormative);
  const auto& seg = s.segments()[0];
  ASSERT_GT(seg.stride_T_s.size(), 20u);
  double lo = 1e9, hi = 0, sum = 0;
  for (double T : seg.stride_T_s) {
    lo = std::min(lo, T);
    hi = std::max(hi, T);
    sum += T;
  }
  const double mean = sum / double(seg.stride_T_s.size());
  EXPECT_NEAR(mean, 1.10, 0.03);  // bovi2011 natural walking
  EXPECT_GT(hi - lo, 0.02);
  const Scenario same = Scenario::FromText("variability 0\nwalk natural 30\n", kNormative);
  EXPECT_DOUBLE_EQ(same.segments()[0].stride_T_s[3], same.segments()[0].stride_T_s[7]);
  // Heel strikes: the left thigh is flexed at its strike, the moment is finite.
  const BodyState b = s.At(seg.stride_t0_s[5] + 0.001);
  EXPECT_LT(b.since_strike_s[0], 0.01);
  EXPECT_GT(b.thigh_rad[0], 0.2);
  EXPECT_TRUE(std::isfinite(b.moment_Nm_per_kg[0]));
}

}  // namespace
}  // namespace exotune::runtime
