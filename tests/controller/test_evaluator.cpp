// The evaluator on the shipped normative data.
#include <gtest/gtest.h>

#include <cmath>
#include <exotune/controller/evaluator.hpp>
#include <exotune/io/normative_csv.hpp>

namespace ctl = exotune::controller;

namespace {
const std::vector<ctl::NormativeActivity>& Data() {
  static const auto d =
      exotune::io::ReadNormativeDir(std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative");
  return d;
}
const ctl::NormativeActivity& Find(const std::string& stem) {
  for (const auto& a : Data())
    if (a.name == stem) return a;
  throw std::runtime_error("no " + stem);
}
}  // namespace

TEST(CosineSimilarity, KnownVectors) {
  EXPECT_NEAR(ctl::CosineSimilarity({1, 0}, {1, 0}), 1.0, 1e-15);
  EXPECT_NEAR(ctl::CosineSimilarity({1, 0}, {0, 1}), 0.0, 1e-15);
  EXPECT_NEAR(ctl::CosineSimilarity({1, 2}, {-1, -2}), -1.0, 1e-15);
  EXPECT_NEAR(ctl::CosineSimilarity({1, NAN, 2}, {1, 5, 2}), 1.0, 1e-15);  // NaN skipped
  EXPECT_EQ(ctl::CosineSimilarity({0, 0}, {1, 2}), 0.0);
}

TEST(Evaluator, ReadsAllNineActivitiesOfTheShippedData) {
  EXPECT_EQ(Data().size(), 9u);
  EXPECT_EQ(Find("bovi2011_adult_stair_descent").kind, ctl::ActivityKind::kDescent);
  EXPECT_EQ(Find("opencap_sit_to_stand").kind, ctl::ActivityKind::kSitToStand);
}

TEST(Evaluator, IsDeterministic) {
  const auto& a = Find("bovi2011_adult_walk_natural");
  const auto r1 = ctl::EvaluateActivity(ctl::ParamSet::Defaults(), a);
  const auto r2 = ctl::EvaluateActivity(ctl::ParamSet::Defaults(), a);
  EXPECT_EQ(r1.sim_power, r2.sim_power);
  EXPECT_EQ(r1.exo_torque_Nm_per_kg, r2.exo_torque_Nm_per_kg);
}

TEST(Evaluator, ZeroStiffnessGivesNoTorqueAndNoWork) {
  ctl::ParamSet p = ctl::ParamSet::Defaults();
  for (auto id :
       {ctl::ParamId::kGaitKExtLeft, ctl::ParamId::kGaitKExtRight, ctl::ParamId::kGaitKFlexLeft,
        ctl::ParamId::kGaitKFlexRight, ctl::ParamId::kStsKLeft, ctl::ParamId::kStsKRight})
    p[id] = 0.0;
  const auto r = ctl::EvaluateActivity(p, Find("bovi2011_adult_walk_natural"));
  EXPECT_EQ(r.exo_positive_work_J_per_kg, 0.0);
  EXPECT_EQ(r.peak_extension_Nm, 0.0);
  EXPECT_EQ(r.bio_positive_work_reduction_pct, 0.0);
}

TEST(Evaluator, BiologicalPowerIsMomentTimesHipVelocity) {
  const auto r =
      ctl::EvaluateActivity(ctl::ParamSet::Defaults(), Find("bovi2011_adult_walk_natural"));
  ASSERT_EQ(r.bio_power_W_per_kg.size(), 101u);
  // Level walking: the hip's positive power burst at push-off/early swing (H3)
  // exceeds 0.5 W/kg, and the moment is extensor in early stance.
  double max_p = 0.0;
  for (double v : r.bio_power_W_per_kg) max_p = std::max(max_p, v);
  EXPECT_GT(max_p, 0.5);
  EXPECT_LT(r.bio_moment_Nm_per_kg[3], 0.0);
  EXPECT_GE(r.sim_power, -1.0);
  EXPECT_LE(r.sim_power, 1.0);
}

TEST(Evaluator, MoreAssistanceGivesMoreExoWork) {
  const auto& a = Find("bovi2011_adult_walk_speedM");
  ctl::EvalOptions lo, hi;
  lo.loa = 0.1;
  hi.loa = 0.3;
  const auto rl = ctl::EvaluateActivity(ctl::ParamSet::Defaults(), a, lo);
  const auto rh = ctl::EvaluateActivity(ctl::ParamSet::Defaults(), a, hi);
  EXPECT_GT(rh.exo_positive_work_J_per_kg, 2.0 * rl.exo_positive_work_J_per_kg);
  EXPECT_NEAR(rh.sim_power, rl.sim_power, 0.05);  // shape barely changes below the limit
}

// Heel strikes on level walking: measured 1.00 at every speed (README); fail below 0.9.
TEST(Evaluator, HeelStrikesDetectedOnLevelWalking) {
  for (const auto& a : Data()) {
    if (a.name.find("walk") == std::string::npos) continue;
    const auto r = ctl::EvaluateActivity(ctl::ParamSet::Defaults(), a);
    EXPECT_GE(r.hs_detection_rate, 0.9) << a.name;
    EXPECT_LT(r.hs_timing_error_ms, 20.0) << a.name;
    EXPECT_GT(r.hs_true, 8) << a.name;
  }
}

TEST(Evaluator, SitToStandHasNoHeelStrikesAndUsesOnlyValidMoments) {
  const auto r = ctl::EvaluateActivity(ctl::ParamSet::Defaults(), Find("opencap_sit_to_stand"));
  EXPECT_EQ(r.hs_true, 0);
  EXPECT_TRUE(std::isnan(r.hs_detection_rate));
  EXPECT_TRUE(std::isfinite(r.sim_power));
  EXPECT_GT(r.peak_extension_Nm, 1.0);  // the STS spring helps the rise
}
