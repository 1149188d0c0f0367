// Each equation of DESIGN.md section 3 against hand-computed values (defaults of the
// parameter table unless a test says otherwise).
#include <gtest/gtest.h>

#include <cmath>

#include "test_util.hpp"

namespace exotune::controller {
namespace {
using testing::kDt_s;
using testing::MakeAssistingController;
using testing::MakeInput;

ControllerOutput TickAt(Controller& c, double l, double r, double torso, int k,
                        std::array<std::int8_t, 2> hs = {0, 0}) {
  auto in = MakeInput(l, r, torso, 1000000 + std::uint64_t(k) * 4000);
  in.heel_strike = hs;
  return c.Tick(in, kDt_s);
}

TEST(Sigmoid, MatchesDefinitionAndIsSafeForHugeArguments) {
  EXPECT_NEAR(Sigmoid(0.0, 1.0, 0.0), 0.5, 1e-15);
  EXPECT_NEAR(Sigmoid(1.0, 2.0, 1.0), 1.0 / (1.0 + std::exp(-1.0)), 1e-15);
  EXPECT_NEAR(Sigmoid(0.2, -25.0, -5.0), 1.0 / (1.0 + std::exp(0.0)), 1e-15);
  for (double x : {-1e308, -1e6, 1e6, 1e308}) {
    const double s = Sigmoid(x, 1e6, 0.0);
    EXPECT_TRUE(std::isfinite(s)) << x;
    EXPECT_GE(s, 0.0);
    EXPECT_LE(s, 1.0);
  }
  EXPECT_EQ(Sigmoid(1e6, 1e6, 0.0), 1.0);
  EXPECT_EQ(Sigmoid(-1e6, 1e6, 0.0), 0.0);
}

// Posture held still: thigh L 0.5, R -0.2, torso 0.1 -> hip L 0.6, R -0.1, velocity 0.
TEST(BasisLayer, SpringsAndSigmoidsMatchHandComputedValues) {
  Controller c(250.0);
  const auto o = TickAt(c, 0.5, -0.2, 0.1, 0);
  const auto& l = o.side[0];
  const auto& r = o.side[1];
  EXPECT_NEAR(l.hip_rad, 0.6, 1e-12);
  EXPECT_NEAR(l.hip_vel_rad_s, 0.0, 1e-12);
  EXPECT_NEAR(l.eta_ext, 0.5, 1e-12);    // sigma(0; -3, 0)
  EXPECT_NEAR(l.eta_flex, 0.5, 1e-12);   // sigma(0; 3, 0)
  EXPECT_NEAR(l.tau_ext, -0.66, 1e-12);  // min(0, 1.2 (0.05 - 0.6))
  EXPECT_NEAR(l.tau_flex, 0.0, 1e-12);   // max(0, 1.5 (0.17 - 0.6))
  EXPECT_NEAR(l.tau_gait, -0.33, 1e-12);
  EXPECT_NEAR(r.tau_ext, 0.0, 1e-12);     // min(0, 1.2 (0.05 + 0.1))
  EXPECT_NEAR(r.tau_flex, 0.405, 1e-12);  // max(0, 1.5 (0.17 + 0.1))
  EXPECT_NEAR(r.tau_gait, 0.2025, 1e-12);
  EXPECT_NEAR(l.tau_sts, -0.35, 1e-12);      // min(0, -0.7 * 0.5)
  EXPECT_NEAR(r.tau_sts, 0.0, 1e-12);        // min(0, -0.7 * -0.2)
  EXPECT_NEAR(l.eta_sts_vel, 0.5, 1e-12);    // sigma(0; -4, 0)
  EXPECT_NEAR(l.eta_sts_torso, 0.5, 1e-12);  // sigma(0.1; 20, 2)
  EXPECT_NEAR(l.tau_sts_mod, -0.0875, 1e-12);
  const double beta = 1.0 / (1.0 + std::exp(20.0 * 0.7 - 3.0));  // sigma(0.7; -20, -3)
  EXPECT_NEAR(o.beta_raw, beta, 1e-15);
  EXPECT_NEAR(l.tau_act, beta * -0.0875 + (1 - beta) * -0.33, 1e-12);
  EXPECT_DOUBLE_EQ(o.loa, 0.0);
  EXPECT_DOUBLE_EQ(l.tau_cmd_Nm, 0.0);  // LoA 0: no torque
}

TEST(BasisLayer, ExtensionSpringRestoresTowardEquilibrium) {
  Controller c(250.0);
  // Flexed beyond theta_ext_eq: pulled back (negative = extension torque).
  EXPECT_LT(TickAt(c, 0.8, 0.0, 0.0, 0).side[0].tau_ext, 0.0);
  Controller c2(250.0);
  // Below theta_ext_eq: silent.
  EXPECT_EQ(TickAt(c2, -0.2, 0.0, 0.0, 0).side[0].tau_ext, 0.0);
}

TEST(BasisLayer, FlexionSpringRestoresTowardEquilibrium) {
  Controller c(250.0);
  EXPECT_GT(TickAt(c, -0.3, 0.0, 0.0, 0).side[0].tau_flex, 0.0);
  Controller c2(250.0);
  EXPECT_EQ(TickAt(c2, 0.5, 0.0, 0.0, 0).side[0].tau_flex, 0.0);
}

TEST(BasisLayer, StsSpringOnlyExtendsAndTorsoGateIgnoresBackwardLean) {
  Controller c(250.0);
  const auto o = TickAt(c, 1.0, 1.0, -0.3, 0);
  EXPECT_NEAR(o.side[0].tau_sts, -0.7, 1e-12);
  // Backward lean is treated as no lean: sigma(max(0, -0.3); 20, 2) = sigma(0; 20, 2).
  EXPECT_NEAR(o.side[0].eta_sts_torso, 1.0 / (1.0 + std::exp(2.0)), 1e-12);
}

TEST(BasisLayer, VelocityComesFromTheFilteredDerivativeOfHipAngle) {
  Controller c(250.0);
  double v = 0.0;
  for (int k = 0; k < 250; ++k) v = TickAt(c, 1.0 * k * kDt_s, 0.0, 0.0, k).side[0].hip_vel_rad_s;
  EXPECT_NEAR(v, 1.0, 1e-3);  // a 1 rad/s ramp, after the 10 Hz filter settles
}

TEST(DescentModulation, AlphaSetOnlyAtHeelStrikeInsideThighRange) {
  Controller c(250.0);
  auto o = TickAt(c, 0.2, 0.1, 0.0, 0);
  EXPECT_EQ(o.side[0].alpha, 0.0);
  o = TickAt(c, 0.2, 0.1, 0.0, 1, {1, 0});
  // sigma(|0.1|; -25, -5) = 1 / (1 + exp(2.5 - 5))
  EXPECT_NEAR(o.side[0].alpha, 1.0 / (1.0 + std::exp(2.5 - 5.0)), 1e-12);
  EXPECT_TRUE(o.side[0].heel_strike);
  EXPECT_EQ(o.side[1].alpha, 0.0);  // the other side had no strike
  EXPECT_NEAR(o.side[0].attenuation, 1.0 - 0.8 * o.side[0].alpha, 1e-12);
  // Between strikes alpha holds.
  const double held = o.side[0].alpha;
  o = TickAt(c, 0.3, -0.3, 0.0, 2);
  EXPECT_EQ(o.side[0].alpha, held);
  // A strike with a thigh outside [thigh_min, thigh_max] (an ascent step) gives 0.
  o = TickAt(c, 0.7, 0.6, 0.0, 3, {1, 0});
  EXPECT_EQ(o.side[0].alpha, 0.0);
}

TEST(DescentModulation, OnlyExtensionIsAttenuated) {
  Controller c(250.0);
  TickAt(c, 0.1, 0.1, 0.0, 0);
  auto o = TickAt(c, 0.1, 0.1, 0.0, 1, {1, 1});  // alpha ~ 0.993 on both sides
  ASSERT_GT(o.side[0].alpha, 0.9);
  // Left flexed (extension torque), right extended (flexion torque).
  o = TickAt(c, 0.5, -0.3, 0.0, 2);
  const auto& l = o.side[0];
  const auto& r = o.side[1];
  ASSERT_LT(l.tau_gait, 0.0);
  ASSERT_GT(r.tau_gait, 0.0);
  EXPECT_NEAR(l.tau_gait_mod, (1.0 - 0.8 * l.alpha) * l.tau_gait, 1e-12);
  EXPECT_DOUBLE_EQ(r.tau_gait_mod, r.tau_gait);
}

TEST(Blend, SeatedOverrideSelectsStsAndEmaSmooths) {
  Controller c(250.0);
  auto o = TickAt(c, 0.5, -0.2, 0.0, 0);  // walking posture: beta ~ 0
  const double b0 = o.beta;
  o = TickAt(c, 1.3, 1.3, 0.0, 1);  // both thighs beyond blend.seated_thigh (1.2)
  EXPECT_DOUBLE_EQ(o.beta_raw, 1.0);
  EXPECT_NEAR(o.beta, b0 + 0.1 * (1.0 - b0), 1e-12);
  o = TickAt(c, 1.3, 1.3, 0.0, 2);
  EXPECT_NEAR(o.beta, b0 + 0.1 * (1.0 - b0) + 0.1 * (1.0 - (b0 + 0.1 * (1.0 - b0))), 1e-12);
}

TEST(Blend, FastDiverginThighsAreNeverSitToStand) {
  Controller c(250.0);
  TickAt(c, 0.0, 0.0, 0.0, 0);
  // Thighs symmetric in angle but separating at 2 rad/s: the velocity gate closes.
  ControllerOutput o;
  for (int k = 1; k < 40; ++k) o = TickAt(c, 0.001 * k * 4, -0.001 * k * 4, 0.0, k);
  EXPECT_GT(std::abs(o.theta_diff_vel_rad_s), 1.0);
  EXPECT_EQ(o.beta_raw, 0.0);
}

TEST(Reset, QuietStandingClearsAlphaLinearlyAfterTWait) {
  Controller c(250.0);
  auto o = TickAt(c, 0.0, 0.0, 0.0, 0, {1, 0});
  const double a0 = o.side[0].alpha;
  ASSERT_NEAR(a0, 1.0 / (1.0 + std::exp(-5.0)), 1e-12);  // sigma(0; -25, -5)
  ASSERT_GE(o.beta, 0.9);  // standing still with thighs together = quiet
  // t_wait = 1 s: alpha holds. Then it decays over t_decay = 1 s.
  for (int k = 1; k < 240; ++k) o = TickAt(c, 0.0, 0.0, 0.0, k);
  EXPECT_DOUBLE_EQ(o.side[0].alpha, a0);
  for (int k = 240; k < 375; ++k) o = TickAt(c, 0.0, 0.0, 0.0, k);  // t = 1.5 s
  EXPECT_NEAR(o.side[0].alpha, 0.5 * a0, 0.02);
  for (int k = 375; k < 520; ++k) o = TickAt(c, 0.0, 0.0, 0.0, k);
  EXPECT_EQ(o.side[0].alpha, 0.0);
}

TEST(LevelOfAssistance, RampsNoFasterThanItsLimit) {
  Controller c(250.0);
  c.SetBodyMass(70.0);
  const auto r = c.RequestLoa(1.0, 0.5);
  EXPECT_TRUE(r.rate_clamped);
  EXPECT_DOUBLE_EQ(r.rate_per_s, 0.1);  // output.loa_rate_max default
  ControllerOutput o;
  for (int k = 0; k < 250; ++k) o = TickAt(c, 0.5, -0.2, 0.0, k);
  EXPECT_NEAR(o.loa, 0.1, 1e-9);
  EXPECT_TRUE(c.RequestLoa(1.7, 0.05).target_clamped);
  EXPECT_TRUE(c.RequestLoa(std::nan(""), 0.05).refused);
}

TEST(OutputStage, TorqueIsScaledByMassAndLoaThenClamped) {
  auto c = MakeAssistingController();
  ControllerOutput o;
  for (int k = 0; k < 500; ++k) o = TickAt(c, 0.5, -0.2, 0.1, k);
  EXPECT_NEAR(o.loa, 1.0, 1e-12);
  EXPECT_NEAR(o.side[0].tau_scaled_Nm, o.side[0].tau_act * 70.0, 1e-9);
  // -0.33 N·m/kg * 70 kg = -23.1 N·m: beyond the 22 N·m limit.
  EXPECT_DOUBLE_EQ(o.side[0].tau_cmd_Nm, -22.0);
  EXPECT_EQ(o.side[0].limit, Fault::kLimitTorque);
  EXPECT_NEAR(o.side[1].tau_cmd_Nm, o.side[1].tau_scaled_Nm, 1e-6);  // 14.2 N·m, unclipped
}

TEST(OutputStage, SlewLimitBoundsTheChangePerTick) {
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kOutSlewLimit] = 10.0;  // N·m/s
  auto c = MakeAssistingController(p);
  ControllerOutput o, prev;
  bool limited = false;
  for (int k = 0; k < 500; ++k) {
    o = TickAt(c, 0.5, -0.2, 0.1, k);
    EXPECT_LE(std::abs(o.side[0].tau_cmd_Nm - prev.side[0].tau_cmd_Nm), 10.0 * kDt_s + 1e-12);
    limited |= o.side[0].limit == Fault::kLimitSlew;
    prev = o;
  }
  EXPECT_TRUE(limited);
}

// --- Faults ------------------------------------------------------------------------

ControllerOutput RunToSteadyAssistance(Controller& c, int ticks = 400) {
  ControllerOutput o;
  for (int k = 0; k < ticks; ++k) o = TickAt(c, 0.5, -0.2, 0.1, k);
  return o;
}

TEST(Faults, NanInputLatchesAndRampsTorqueToZeroWithinFaultRamp) {
  auto c = MakeAssistingController();
  auto o = RunToSteadyAssistance(c);
  ASSERT_LT(o.side[0].tau_cmd_Nm, -20.0);
  auto in = MakeInput(std::nan(""), -0.2, 0.1, 1000000 + 400 * 4000);
  o = c.Tick(in, kDt_s);
  EXPECT_EQ(o.fault, Fault::kNonFiniteInput);
  double last = o.side[0].tau_cmd_Nm;
  const int ramp_ticks = int(0.2 / kDt_s);  // safety.fault_ramp = 0.2 s
  for (int k = 1; k <= ramp_ticks + 1; ++k) {
    o = TickAt(c, 0.5, -0.2, 0.1, 400 + k);
    EXPECT_TRUE(std::isfinite(o.side[0].tau_cmd_Nm));
    EXPECT_LE(std::abs(o.side[0].tau_cmd_Nm), std::abs(last) + 1e-9) << "never grows";
    last = o.side[0].tau_cmd_Nm;
  }
  EXPECT_EQ(o.side[0].tau_cmd_Nm, 0.0);
  EXPECT_EQ(o.side[1].tau_cmd_Nm, 0.0);
  // Still latched with good inputs; LoA requests are refused.
  for (int k = 0; k < 100; ++k) o = TickAt(c, 0.5, -0.2, 0.1, 500 + k);
  EXPECT_EQ(o.fault, Fault::kNonFiniteInput);
  EXPECT_EQ(o.side[0].tau_cmd_Nm, 0.0);
  EXPECT_TRUE(c.RequestLoa(1.0, 0.1).refused);
}

// A finite value no sensor can report (corrupt data: a 3e38 rad pitch, 100 g) latches
// its own fault in every channel, and the torque ramps to zero; values at the edges of
// the sensors' ranges are accepted.
TEST(Faults, FiniteButImpossibleSensorValueLatchesOutOfRange) {
  for (int channel = 0; channel < 8; ++channel) {
    auto c = MakeAssistingController();
    auto o = RunToSteadyAssistance(c);
    ASSERT_LT(o.side[0].tau_cmd_Nm, -20.0);
    // At the edge: no fault.
    auto edge = MakeInput(0.5, -0.2, 0.1, 1000000 + 400 * 4000);
    edge.thigh[1].accel_normal_mps2 = kSensorAccelMax_mps2;
    edge.hip_vel_rad_s = {kSensorHipVelMax_rad_s, kNaN};
    EXPECT_EQ(c.Tick(edge, kDt_s).fault, Fault::kNone) << "channel " << channel;
    auto in = MakeInput(0.5, -0.2, 0.1, 1000000 + 401 * 4000);
    switch (channel) {
      case 0:
        in.thigh[0].angle_rad = 3e38;
        break;
      case 1:
        in.thigh[1].angle_rad = -4.0;
        break;
      case 2:
        in.torso.angle_rad = 3.2;
        break;
      case 3:
        in.thigh[0].accel_normal_mps2 = 1e3;
        break;
      case 4:
        in.thigh[1].accel_normal_mps2 = -200.0;
        break;
      case 5:
        in.torso.accel_vertical_mps2 = 1e9;
        break;
      case 6:
        in.hip_vel_rad_s = {60.0, kNaN};
        break;
      default:
        in.hip_vel_rad_s = {0.0, -1e6};
        break;
    }
    o = c.Tick(in, kDt_s);
    EXPECT_EQ(o.fault, Fault::kInputOutOfRange) << "channel " << channel;
    const int ramp_ticks = int(0.2 / kDt_s);  // safety.fault_ramp = 0.2 s
    for (int k = 1; k <= ramp_ticks + 1; ++k) o = TickAt(c, 0.5, -0.2, 0.1, 401 + k);
    EXPECT_EQ(o.side[0].tau_cmd_Nm, 0.0) << "channel " << channel;
    EXPECT_EQ(o.fault, Fault::kInputOutOfRange) << "latched, channel " << channel;
  }
}

TEST(Faults, ClearRestartsFromZeroAssistance) {
  auto c = MakeAssistingController();
  RunToSteadyAssistance(c);
  c.RaiseFault(Fault::kActuatorOverTemp);
  for (int k = 0; k < 100; ++k) TickAt(c, 0.5, -0.2, 0.1, 400 + k);
  c.ClearFault();
  const auto o = TickAt(c, 0.5, -0.2, 0.1, 500);
  EXPECT_EQ(o.fault, Fault::kNone);
  EXPECT_EQ(o.loa, 0.0);
  EXPECT_EQ(o.side[0].tau_cmd_Nm, 0.0);
}

TEST(Faults, StaleImuLatchesItsOwnCode) {
  auto c = MakeAssistingController();
  RunToSteadyAssistance(c, 10);
  ControllerOutput o;
  for (int k = 10; k < 20; ++k) {
    auto in = MakeInput(0.5, -0.2, 0.1, 1000000 + std::uint64_t(k) * 4000);
    in.thigh[1].valid = false;  // right thigh IMU stops
    o = c.Tick(in, kDt_s);
  }
  EXPECT_EQ(o.fault, Fault::kImuStaleRight);  // 20 ms timeout passed after 6 ticks
}

TEST(Faults, OldTimestampIsStaleEvenIfMarkedValid) {
  Controller c(250.0);
  auto in = MakeInput(0.0, 0.0, 0.0, 1000000);
  in.torso.t_sample_us = 1000000 - 50000;  // 50 ms old
  EXPECT_EQ(c.Tick(in, kDt_s).fault, Fault::kImuStaleTorso);
}

TEST(Faults, EstopAndBadTimeStepLatch) {
  Controller c(250.0);
  auto in = MakeInput(0.0, 0.0, 0.0, 1000000);
  in.estop = true;
  EXPECT_EQ(c.Tick(in, kDt_s).fault, Fault::kEstop);
  Controller c2(250.0);
  EXPECT_EQ(c2.Tick(MakeInput(0.0, 0.0, 0.0, 1000000), std::nan("")).fault, Fault::kBadTimeStep);
}

TEST(Params, InvalidSetChangesNothing) {
  Controller c(250.0);
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kGaitKExtLeft] = -1.0;
  EXPECT_FALSE(c.SetParams(p).ok());
  EXPECT_EQ(c.params(), ParamSet::Defaults());
  EXPECT_FALSE(c.SetBodyMass(0.0));
  EXPECT_FALSE(c.SetBodyMass(std::nan("")));
}

TEST(HeelStrikeDetector, ThighSpikeOnLeadingLegIsAStrikeOnce) {
  Controller c(250.0);
  ControllerOutput o;
  int strikes = 0;
  for (int k = 0; k < 200; ++k) {
    auto in = MakeInput(0.4, -0.3, 0.0, 1000000 + std::uint64_t(k) * 4000);
    in.heel_strike = {-1, -1};
    if (k >= 100 && k < 104) in.thigh[0].accel_normal_mps2 = 40.0;  // 16 ms impact
    if (k >= 100 && k < 104) in.thigh[1].accel_normal_mps2 = 40.0;  // felt on the trailing leg
    o = c.Tick(in, kDt_s);
    strikes += o.side[0].heel_strike;
    EXPECT_FALSE(o.side[1].heel_strike) << "trailing leg never strikes";
  }
  EXPECT_EQ(strikes, 1);
}

TEST(HeelStrikeDetector, PelvisDecelerationBacksUpASoftLanding) {
  Controller c(250.0);
  int strikes = 0;
  for (int k = 0; k < 200; ++k) {
    auto in = MakeInput(0.2, 0.1, 0.0, 1000000 + std::uint64_t(k) * 4000);
    in.heel_strike = {-1, -1};
    in.torso.accel_vertical_mps2 = 9.81 + ((k >= 100 && k < 103) ? 15.0 : 0.0);
    strikes += c.Tick(in, kDt_s).side[0].heel_strike;
  }
  EXPECT_EQ(strikes, 1);
}

}  // namespace
}  // namespace exotune::controller

namespace exotune::controller {
namespace {
TEST(BasisLayer, HeldSampleKeepsVelocityInsteadOfGlitching) {
  Controller steady(250.0), dropped(250.0);
  double v_steady = 0.0, v_dropped = 0.0, worst = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double th = 0.5 * k * testing::kDt_s;  // 0.5 rad/s
    auto in = testing::MakeInput(th, 0.0, 0.0, 1000000 + std::uint64_t(k) * 4000);
    v_steady = steady.Tick(in, testing::kDt_s).side[0].hip_vel_rad_s;
    if (k % 7 == 3) {  // every 7th left-thigh and torso sample lost (held)
      in.thigh[0].valid = false;
      in.torso.valid = false;
    }
    v_dropped = dropped.Tick(in, testing::kDt_s).side[0].hip_vel_rad_s;
    if (k > 100) worst = std::max(worst, std::abs(v_dropped - 0.5));
  }
  EXPECT_NEAR(v_steady, 0.5, 1e-3);
  EXPECT_LT(worst, 1e-6) << "a held sample must not read as a stop and a double step";
}

TEST(LevelOfAssistance, ClampedRequestIsReportedWhileRamping) {
  Controller c(250.0);
  c.RequestLoa(0.5, 5.0);  // rate above output.loa_rate_max
  auto o = c.Tick(testing::MakeInput(0.0, 0.0, 0.0, 1000000), testing::kDt_s);
  EXPECT_EQ(o.limit, Fault::kLimitLoaRate);
  c.RequestLoa(3.0, 0.05);  // target above 1
  o = c.Tick(testing::MakeInput(0.0, 0.0, 0.0, 1004000), testing::kDt_s);
  EXPECT_EQ(o.limit, Fault::kLimitLoaTarget);
}
}  // namespace
}  // namespace exotune::controller

namespace exotune::controller {
namespace {
TEST(Faults, EstopCommandsZeroTorqueOnTheNextTick) {
  auto c = testing::MakeAssistingController();
  ControllerOutput o;
  for (int k = 0; k < 400; ++k) {
    o = c.Tick(testing::MakeInput(0.5, -0.2, 0.1, 1000000 + std::uint64_t(k) * 4000),
               testing::kDt_s);
  }
  ASSERT_LT(o.side[0].tau_cmd_Nm, -20.0);
  c.RaiseFault(Fault::kActuatorOverTemp);  // a ramping fault first ...
  o = c.Tick(testing::MakeInput(0.5, -0.2, 0.1, 1000000 + 400 * 4000), testing::kDt_s);
  ASSERT_NE(o.side[0].tau_cmd_Nm, 0.0);
  c.RaiseFault(Fault::kEstop);  // ... then the stop: no ramp
  o = c.Tick(testing::MakeInput(0.5, -0.2, 0.1, 1000000 + 401 * 4000), testing::kDt_s);
  EXPECT_EQ(o.side[0].tau_cmd_Nm, 0.0);
  EXPECT_EQ(o.side[1].tau_cmd_Nm, 0.0);
  EXPECT_EQ(o.fault, Fault::kActuatorOverTemp);  // the first fault stays the latched one
}
}  // namespace
}  // namespace exotune::controller
