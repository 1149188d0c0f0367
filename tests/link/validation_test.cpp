// ValidateCommand: every rule of the device, one behaviour per test, and the
// cross-fade of parameters changed while assisting.
#include <gtest/gtest.h>

#include <cmath>
#include <exotune/link/validation.hpp>
#include <limits>

namespace exotune::link {
namespace {

using controller::ParamId;
using controller::ParamSet;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

DeviceView Idle(std::uint64_t version = 3) {
  DeviceView v;
  v.state = DeviceState::kIdle;
  v.params_version = version;
  return v;
}

DeviceView Assisting() {
  DeviceView v = Idle();
  v.state = DeviceState::kAssisting;
  return v;
}

Command ParamsCommand(const ParamSet& p, std::uint64_t based_on = 3) {
  Command c;
  c.device_id = "exo";
  c.console_id = "console-1";
  c.request_id = 7;
  c.kind = CommandKind::kSetParams;
  c.values = ToNamedValues(p);
  c.based_on_version = based_on;
  c.schema_hash = controller::kSchemaHash;
  return c;
}

Command Loa(double target, double rate) {
  Command c;
  c.console_id = "console-1";
  c.kind = CommandKind::kSetLoa;
  c.loa_target = target;
  c.loa_rate_per_s = rate;
  return c;
}

Command Simple(CommandKind k) {
  Command c;
  c.console_id = "console-1";
  c.kind = k;
  return c;
}

TEST(ValidateParams, WholeValidSetIsAcceptedWithTheNextVersion) {
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kGaitKExtLeft] = 2.0;
  const Verdict v = ValidateCommand(ParamsCommand(p), Idle(3));
  ASSERT_TRUE(v.accepted()) << v.text;
  EXPECT_EQ(v.command.params_version, 4u);
  EXPECT_EQ(v.command.params, p);
}

TEST(ValidateParams, NonFiniteValueIsRejectedNamingTheParameter) {
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kGaitWExt] = kNaN;
  const Verdict v = ValidateCommand(ParamsCommand(p), Idle());
  EXPECT_EQ(v.reason, Reason::kNonFinite);
  EXPECT_NE(v.text.find("gait.w_ext"), std::string::npos);
  p[ParamId::kGaitWExt] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ValidateCommand(ParamsCommand(p), Idle()).reason, Reason::kNonFinite);
}

TEST(ValidateParams, OutOfRangeValueIsRejectedWithTheBound) {
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kOutTorqueLimit] = 30.0;
  const Verdict v = ValidateCommand(ParamsCommand(p), Idle());
  EXPECT_EQ(v.result, AckResult::kRejected);
  EXPECT_EQ(v.reason, Reason::kOutOfRange);
  EXPECT_NE(v.text.find("output.torque_limit = 30 above maximum 25"), std::string::npos) << v.text;
}

TEST(ValidateParams, UnknownNameIsRejected) {
  Command c = ParamsCommand(ParamSet::Defaults());
  c.values.push_back({"gait.k_banana", 1.0});
  const Verdict v = ValidateCommand(c, Idle());
  EXPECT_EQ(v.reason, Reason::kUnknownParam);
  EXPECT_NE(v.text.find("gait.k_banana"), std::string::npos);
}

TEST(ValidateParams, MissingNameIsRejectedBecauseSetsAreWhole) {
  Command c = ParamsCommand(ParamSet::Defaults());
  c.values.pop_back();
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kMissingParam);
}

TEST(ValidateParams, DuplicateNameIsRejected) {
  Command c = ParamsCommand(ParamSet::Defaults());
  c.values.push_back(c.values.front());
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kDuplicateParam);
}

TEST(ValidateParams, WrongSchemaHashIsRejected) {
  Command c = ParamsCommand(ParamSet::Defaults());
  c.schema_hash ^= 1;
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kSchemaMismatch);
}

TEST(ValidateParams, StaleBasedOnVersionIsRejected) {
  const Verdict v = ValidateCommand(ParamsCommand(ParamSet::Defaults(), 2), Idle(3));
  EXPECT_EQ(v.reason, Reason::kStaleVersion);
  EXPECT_NE(v.text.find("device is at version 3"), std::string::npos);
}

TEST(ValidateParams, InconsistentSetIsRejected) {
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kDescentThighMin] = 0.4;
  p[ParamId::kDescentThighMax] = 0.3;
  EXPECT_EQ(ValidateCommand(ParamsCommand(p), Idle()).reason, Reason::kInconsistentParams);
}

TEST(ValidateParams, TooManyValuesAreRejected) {
  Command c = ParamsCommand(ParamSet::Defaults());
  c.values.resize(kMaxParamsOnWire + 1, {"x", 0.0});
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kTooManyParams);
}

TEST(ValidateParams, NonLiveParameterRefusedWhileAssisting) {
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kOutVelCutoff] = 12.0;
  const Verdict v = ValidateCommand(ParamsCommand(p), Assisting());
  EXPECT_EQ(v.reason, Reason::kRefusedWhileAssisting);
  EXPECT_NE(v.text.find("output.vel_cutoff"), std::string::npos);
}

TEST(ValidateParams, LiveParameterAcceptedWhileAssistingWithCrossfade) {
  ParamSet p = ParamSet::Defaults();
  p[ParamId::kGaitKFlexRight] = 2.5;
  const Verdict v = ValidateCommand(ParamsCommand(p), Assisting());
  EXPECT_TRUE(v.accepted());
  EXPECT_NE(v.text.find("cross-fade"), std::string::npos);
}

TEST(ValidateLoa, TargetOutsideZeroOneIsRefusedAsAbsurd) {
  EXPECT_EQ(ValidateCommand(Loa(5.0, 0.1), Idle()).reason, Reason::kAbsurdLoaTarget);
  EXPECT_EQ(ValidateCommand(Loa(-0.1, 0.1), Idle()).reason, Reason::kAbsurdLoaTarget);
}

TEST(ValidateLoa, NonFiniteIsRefused) {
  EXPECT_EQ(ValidateCommand(Loa(kNaN, 0.1), Idle()).reason, Reason::kNonFinite);
  EXPECT_EQ(ValidateCommand(Loa(0.5, kNaN), Idle()).reason, Reason::kNonFinite);
}

TEST(ValidateLoa, NonPositiveRateIsRefused) {
  EXPECT_EQ(ValidateCommand(Loa(0.5, 0.0), Idle()).reason, Reason::kBadLoaRate);
}

TEST(ValidateLoa, RateAboveTheTableLimitIsClampedAndSaysSo) {
  const Verdict v = ValidateCommand(Loa(0.5, 10.0), Idle());
  EXPECT_EQ(v.result, AckResult::kAcceptedClamped);
  EXPECT_EQ(v.reason, Reason::kLoaRateClamped);
  EXPECT_DOUBLE_EQ(v.command.loa_rate_per_s, ParamSet::Defaults()[ParamId::kOutLoaRateMax]);
  EXPECT_DOUBLE_EQ(v.command.loa_target, 0.5);
}

TEST(ValidateLoa, TargetAboveTheDeviceCeilingIsClamped) {
  DeviceView view = Idle();
  view.loa_max = 0.6;
  const Verdict v = ValidateCommand(Loa(0.9, 0.05), view);
  EXPECT_EQ(v.result, AckResult::kAcceptedClamped);
  EXPECT_EQ(v.reason, Reason::kLoaTargetClamped);
  EXPECT_DOUBLE_EQ(v.command.loa_target, 0.6);
}

TEST(ValidateLoa, RefusedWhileAFaultIsLatched) {
  DeviceView view = Idle();
  view.fault = controller::Fault::kImuStaleLeft;
  EXPECT_EQ(ValidateCommand(Loa(0.5, 0.05), view).reason, Reason::kFaultLatched);
}

TEST(ValidateParticipant, RefusedWhileAssisting) {
  Command c = Simple(CommandKind::kSetParticipant);
  c.participant_code = "P-012";
  c.body_mass_kg = 80;
  EXPECT_TRUE(ValidateCommand(c, Idle()).accepted());
  EXPECT_EQ(ValidateCommand(c, Assisting()).reason, Reason::kRefusedWhileAssisting);
}

TEST(ValidateParticipant, BadMassOrCodeIsRefused) {
  Command c = Simple(CommandKind::kSetParticipant);
  c.participant_code = "P-012";
  c.body_mass_kg = 10;
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kBadBodyMass);
  c.body_mass_kg = kNaN;
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kNonFinite);
  c.body_mass_kg = 70;
  c.participant_code = "Robert'); DROP";
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kBadParticipantCode);
  c.participant_code = "";
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kBadParticipantCode);
}

TEST(ValidateState, StartRefusedWhileFaultedOrNotReady) {
  DeviceView view = Idle();
  view.fault = controller::Fault::kEstop;
  EXPECT_EQ(ValidateCommand(Simple(CommandKind::kStart), view).reason, Reason::kFaultLatched);
  view = Idle();
  view.state = DeviceState::kInit;
  EXPECT_EQ(ValidateCommand(Simple(CommandKind::kStart), view).reason, Reason::kNotReady);
}

TEST(ValidateState, EstopStopAndClearAreAcceptedInEveryState) {
  for (auto s : {DeviceState::kInit, DeviceState::kIdle, DeviceState::kAssisting,
                 DeviceState::kFaulted, DeviceState::kStopping}) {
    DeviceView view = Idle();
    view.state = s;
    view.fault = s == DeviceState::kFaulted ? controller::Fault::kEstop : controller::Fault::kNone;
    for (auto k : {CommandKind::kEstop, CommandKind::kStop, CommandKind::kClearFault})
      EXPECT_TRUE(ValidateCommand(Simple(k), view).accepted()) << ToString(s) << " " << ToString(k);
  }
}

TEST(ValidateState, CalibrationIsRefusedWhileAssistingOrNotReady) {
  EXPECT_TRUE(ValidateCommand(Simple(CommandKind::kCalibrate), Idle()).accepted());
  EXPECT_EQ(ValidateCommand(Simple(CommandKind::kCalibrate), Assisting()).reason,
            Reason::kRefusedWhileAssisting);
  DeviceView view = Idle();
  view.state = DeviceState::kInit;
  EXPECT_EQ(ValidateCommand(Simple(CommandKind::kCalibrate), view).reason, Reason::kNotReady);
}

TEST(ValidateCommand, UnknownKindAndMissingConsoleIdAreRefused) {
  Command c = Simple(static_cast<CommandKind>(42));
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kUnknownKind);
  c = Simple(CommandKind::kStop);
  c.console_id.clear();
  EXPECT_EQ(ValidateCommand(c, Idle()).reason, Reason::kBadConsoleId);
}

TEST(ParamCrossfade, BlendsLiveParametersLinearlyAndEndsAtTheTarget) {
  ParamSet from = ParamSet::Defaults(), to = from;
  to[ParamId::kGaitKExtLeft] = from[ParamId::kGaitKExtLeft] + 1.0;
  ParamCrossfade f;
  f.Start(from, to, 0.5);
  const ParamSet& mid = f.Step(0.25);
  EXPECT_NEAR(mid[ParamId::kGaitKExtLeft], from[ParamId::kGaitKExtLeft] + 0.5, 1e-12);
  EXPECT_TRUE(f.active());
  const ParamSet& end = f.Step(0.25);
  EXPECT_EQ(end, to);
  EXPECT_FALSE(f.active());
}

TEST(ParamCrossfade, StepsAreSmallSoTheLawNeverJumps) {
  ParamSet from = ParamSet::Defaults(), to = from;
  to[ParamId::kGaitKFlexLeft] = 5.0;  // the whole range in one change
  ParamCrossfade f;
  f.Start(from, to);
  double prev = from[ParamId::kGaitKFlexLeft], max_step = 0;
  while (f.active()) {
    const double v = f.Step(0.004)[ParamId::kGaitKFlexLeft];
    max_step = std::max(max_step, std::fabs(v - prev));
    prev = v;
    EXPECT_TRUE(controller::ValidateSet(f.Step(0.0)).ok());
  }
  EXPECT_LT(max_step, (5.0 - from[ParamId::kGaitKFlexLeft]) * 0.004 / kCrossfadeTime_s + 1e-9);
}

}  // namespace
}  // namespace exotune::link
