// The fit library: problem checks, objective terms, determinism per seed.
#include <gtest/gtest.h>

#include <cmath>
#include <exotune/design/fit.hpp>
#include <exotune/io/normative_csv.hpp>
#include <string>

namespace ctl = exotune::controller;
namespace design = exotune::design;

namespace {

const ctl::NormativeActivity& WalkNatural() {
  static const auto a =
      exotune::io::ReadNormativeCsv(std::string(EXOTUNE_SOURCE_DIR) +
                                    "/assets/normative/bovi2011/bovi2011_adult_walk_natural.csv");
  return a;
}

// A small gait problem over one activity (fast enough for a unit test).
design::FitProblem MakeWalkProblem() {
  design::FitProblem p;
  p.activities = {WalkNatural()};
  p.weights = {1.0};
  p.base = ctl::ParamSet::Defaults();
  p.free = design::GaitFreeParams();
  p.start = design::ValuesOf(p.free, p.base);
  p.eval.strides = 3;
  p.eval.warmup_strides = 1;
  return p;
}

design::OptimizerSettings SmallBudget(std::uint64_t seed) {
  design::OptimizerSettings s;
  s.starts = 2;
  s.max_evals_per_start = 40;
  s.polish_max_evals = 5000;
  s.polish_ftol_rel = 1e-5;
  s.seed = seed;
  return s;
}

}  // namespace

TEST(FreeParams, GaitPairsAreTiedLeftAndRight) {
  const auto free = design::GaitFreeParams();
  ASSERT_EQ(free.size(), 8u);
  EXPECT_EQ(free[0].name, "gait.k_ext");
  ASSERT_EQ(free[0].ids.size(), 2u);
  const auto p =
      design::WithValues(free, {2.0, 0.1, 1.0, 0.2, -3, 0, 3, 0}, ctl::ParamSet::Defaults());
  EXPECT_EQ(p[ctl::ParamId::kGaitKExtLeft], 2.0);
  EXPECT_EQ(p[ctl::ParamId::kGaitKExtRight], 2.0);
  EXPECT_EQ(free[0].min, ctl::Spec(ctl::ParamId::kGaitKExtLeft).min);
  EXPECT_EQ(free[0].max, ctl::Spec(ctl::ParamId::kGaitKExtLeft).max);
}

TEST(CheckProblem, RejectsAStartPointOutsideTheBoundsAndNamesIt) {
  auto p = MakeWalkProblem();
  p.free[4].min = 0.0;  // gait.w_ext, whose default is -3 s/rad
  p.free[4].max = 5.0;
  try {
    design::CheckProblem(p);
    FAIL() << "accepted a start outside its bounds";
  } catch (const design::FitInputError& e) {
    EXPECT_NE(std::string(e.what()).find("gait.w_ext"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("outside its bounds"), std::string::npos) << e.what();
  }
}

TEST(CheckProblem, RejectsBoundsBeyondTheTable) {
  auto p = MakeWalkProblem();
  p.free[0].max = 50.0;  // gait.k_ext, table max 5
  EXPECT_THROW(design::CheckProblem(p), design::FitInputError);
}

TEST(CheckProblem, RejectsNegativeAndAllZeroWeights) {
  auto p = MakeWalkProblem();
  p.weights = {-1.0};
  EXPECT_THROW(design::CheckProblem(p), design::FitInputError);
  p.weights = {0.0};
  EXPECT_THROW(design::CheckProblem(p), design::FitInputError);
  p.weights = {std::nan("")};
  EXPECT_THROW(design::CheckProblem(p), design::FitInputError);
}

TEST(CheckProblem, RejectsASyntheticActivityWithWeight) {
  auto p = MakeWalkProblem();
  p.activities[0].synthetic = true;
  EXPECT_THROW(design::CheckProblem(p), design::FitInputError);
}

TEST(Objective, StaticTermIsZeroWhenTheSpringsAreSilentAtZeroAngle) {
  auto p = MakeWalkProblem();
  p.base[ctl::ParamId::kGaitThetaExtEqLeft] = p.base[ctl::ParamId::kGaitThetaExtEqRight] = 0.1;
  p.base[ctl::ParamId::kGaitThetaFlexEqLeft] = p.base[ctl::ParamId::kGaitThetaFlexEqRight] = -0.1;
  p.start = design::ValuesOf(p.free, p.base);
  const design::Objective obj(p);
  EXPECT_NEAR(obj.At(p.base).static_torque, 0.0, 1e-12);
}

TEST(Objective, StaticTermGrowsWithTheStandingTorque) {
  auto p = MakeWalkProblem();
  p.terms.static_at_basis = true;
  auto at = [&](double theta_flex_eq) {
    auto q = p.base;
    q[ctl::ParamId::kGaitThetaFlexEqLeft] = q[ctl::ParamId::kGaitThetaFlexEqRight] = theta_flex_eq;
    return design::Objective(p).At(q).static_torque;
  };
  EXPECT_GT(at(0.3), at(0.1));
  EXPECT_GT(at(0.1), 0.0);
}

TEST(Objective, SignTermIsZeroWithoutAssistanceAndTorqueTermIsOne) {
  // k = 0 everywhere: no torque, so nothing against the moment and the whole moment missed.
  auto p = MakeWalkProblem();
  for (auto id :
       {ctl::ParamId::kGaitKExtLeft, ctl::ParamId::kGaitKExtRight, ctl::ParamId::kGaitKFlexLeft,
        ctl::ParamId::kGaitKFlexRight, ctl::ParamId::kStsKLeft, ctl::ParamId::kStsKRight})
    p.base[id] = 0.0;
  p.start = design::ValuesOf(p.free, p.base);
  const auto v = design::Objective(p).At(p.base);
  EXPECT_NEAR(v.sign, 0.0, 1e-12);
  EXPECT_NEAR(v.torque, 1.0, 1e-9);
  EXPECT_NEAR(v.power, 1.0, 1e-9);  // SIM of a zero curve is 0
}

TEST(Fit, IsDeterministicForASeedAndImprovesOnTheStart) {
  const auto p = MakeWalkProblem();
  const auto a = design::Fit(p, SmallBudget(7));
  const auto b = design::Fit(p, SmallBudget(7));
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.objective.total, b.objective.total);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_LT(a.objective.total, a.start_objective.total);
  for (std::size_t i = 0; i < p.free.size(); ++i) {
    EXPECT_GE(a.x[i], p.free[i].min);
    EXPECT_LE(a.x[i], p.free[i].max);
  }
}

TEST(Fit, FailsClearlyWhenThePolishCannotConverge) {
  auto s = SmallBudget(1);
  s.polish_max_evals = 3;
  try {
    design::Fit(MakeWalkProblem(), s);
    FAIL() << "a 3-evaluation polish converged";
  } catch (const design::FitError& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
  }
}
