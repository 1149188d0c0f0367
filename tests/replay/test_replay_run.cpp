// The replay loop over hand-made logs with answers computed here from DESIGN.md section 3,
// and the bit-for-bit round trip through the daemon's log writer.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <exotune/controller/controller.hpp>
#include <functional>
#include <set>
#include <string>

#include "param_crossfade.hpp"
#include "replay_input.hpp"
#include "replay_log.hpp"
#include "replay_params.hpp"
#include "replay_run.hpp"
#include "replay_test_util.hpp"

namespace exotune::replay {
namespace {

namespace ctl = exotune::controller;
using ctl::ParamId;
using test::MakeLog;

constexpr double kTol = 1e-12;
const ctl::ParamSet kDefaults = ctl::ParamSet::Defaults();

// sigma(x; w, phi) = 1 / (1 + exp(-w x + phi)), written out independently of the law.
double Sigma(double x, double w, double phi) { return 1.0 / (1.0 + std::exp(-w * x + phi)); }

// A constant pose with given hip velocities; no heel strikes (constant accelerations).
struct Pose {
  double thigh_l = 0.5, thigh_r = -0.2, torso = 0.1, vel_l = 0.4, vel_r = -0.3;
};

InputLog PoseLog(const Pose& p, int rows, std::vector<std::string> extra = {},
                 std::function<std::string(const std::string&, int)> extra_value = nullptr) {
  std::vector<std::string> cols = {"time_s",
                                   "thigh_l_rad",
                                   "thigh_r_rad",
                                   "torso_rad",
                                   "accel_normal_l_mps2",
                                   "accel_normal_r_mps2",
                                   "accel_vertical_torso_mps2",
                                   "hip_vel_l_rad_s",
                                   "hip_vel_r_rad_s"};
  cols.insert(cols.end(), extra.begin(), extra.end());
  auto value = [&](const std::string& c, int i) -> std::string {
    if (extra_value) {
      const std::string v = extra_value(c, i);
      if (!v.empty()) return v;
    }
    if (c == "thigh_l_rad") return test::Num(p.thigh_l);
    if (c == "thigh_r_rad") return test::Num(p.thigh_r);
    if (c == "torso_rad") return test::Num(p.torso);
    if (c == "hip_vel_l_rad_s") return test::Num(p.vel_l);
    if (c == "hip_vel_r_rad_s") return test::Num(p.vel_r);
    if (c == "accel_vertical_torso_mps2") return "9.81";
    return "0";
  };
  ReadOptions o;
  o.nan_as_fault = true;
  return ParseInputLog(MakeLog(cols, rows, value), "pose.csv", o);
}

// A synthetic gait at time t (a 1.1 s stride, the thighs half a stride apart, a strike
// spike at each one's stride start), stamped t_us; the torso sways by `torso_sway`.
ctl::ControllerInput SyntheticGait(double t, std::uint64_t t_us, double torso_sway) {
  ctl::ControllerInput in;
  in.t_us = t_us;
  const double ph = std::fmod(t, 1.1) / 1.1;
  for (std::size_t s = 0; s < 2; ++s) {
    auto& th = in.thigh[s];
    th.angle_rad = 0.15 + 0.4 * std::sin(6.283185307179586 * (ph + 0.5 * static_cast<double>(s)));
    th.accel_normal_mps2 = std::fmod(ph + 0.5 * static_cast<double>(s), 1.0) < 0.02 ? 25.0 : 0.3;
    th.valid = true;
    th.t_sample_us = t_us;
  }
  in.torso.angle_rad = 0.08 + torso_sway * std::sin(12.566 * t);
  in.torso.accel_vertical_mps2 = 9.81 + (ph < 0.02 ? 4.0 : 0.0);
  in.torso.valid = true;
  in.torso.t_sample_us = t_us;
  return in;
}

RunOptions Options(double mass_kg, double loa, bool settle = false) {
  RunOptions o;
  o.mass_kg = mass_kg;
  o.loa = loa;
  o.settle = settle;
  return o;
}

TEST(ReplayRun, BasisLayerAndBlendMatchHandComputedValues) {
  const Pose pose;
  const auto log = PoseLog(pose, 20);
  Replay replay(log, kDefaults, Options(80.0, 1.0));
  ctl::ControllerOutput o;
  for (std::size_t i = 0; i < log.rows; ++i) o = replay.Step(i);

  const double p = kDefaults[ParamId::kGaitPhiExt];  // 0 with the defaults
  const double hip_l = pose.thigh_l + pose.torso, hip_r = pose.thigh_r + pose.torso;
  // Left: flexed beyond both equilibria, so only the extension spring acts.
  const auto& l = o.side[0];
  EXPECT_NEAR(l.hip_rad, 0.6, kTol);
  EXPECT_NEAR(l.hip_vel_rad_s, 0.4, kTol);  // the given velocity, as is
  EXPECT_NEAR(l.tau_ext, 1.2 * (0.05 - hip_l), kTol);
  EXPECT_NEAR(l.tau_flex, 0.0, kTol);
  EXPECT_NEAR(l.eta_ext, Sigma(0.4, -3.0, p), kTol);
  EXPECT_NEAR(l.eta_flex, Sigma(0.4, 3.0, 0.0), kTol);
  EXPECT_NEAR(l.tau_gait, l.eta_ext * 1.2 * (0.05 - hip_l), kTol);
  EXPECT_NEAR(l.tau_sts, -0.7 * pose.thigh_l, kTol);
  EXPECT_NEAR(l.eta_sts_vel, Sigma(0.4, -4.0, 0.0), kTol);
  EXPECT_NEAR(l.eta_sts_torso, Sigma(0.1, 20.0, 2.0), kTol);  // = 0.5
  EXPECT_NEAR(l.tau_sts_mod, -0.7 * 0.5 * Sigma(0.4, -4.0, 0.0) * 0.5, kTol);
  // Right: extended below both equilibria, so only the flexion spring acts.
  const auto& r = o.side[1];
  EXPECT_NEAR(r.tau_ext, 0.0, kTol);
  EXPECT_NEAR(r.tau_flex, 1.5 * (0.17 - hip_r), kTol);
  EXPECT_NEAR(r.tau_gait, Sigma(-0.3, 3.0, 0.0) * 1.5 * (0.17 - hip_r), kTol);
  EXPECT_NEAR(r.tau_sts, 0.0, kTol);  // min(0, -k * (-0.2)) = 0
  // Blend: thighs 0.7 rad apart and still, so beta = sigma(0.7; -20, -3) (EMA of a constant).
  const double beta = Sigma(0.7, -20.0, -3.0);
  EXPECT_NEAR(o.theta_diff_rad, 0.7, kTol);
  EXPECT_NEAR(o.beta_raw, beta, kTol);
  EXPECT_NEAR(o.beta, beta, kTol);
  // No heel strike: no attenuation.
  EXPECT_EQ(l.alpha, 0.0);
  EXPECT_EQ(l.attenuation, 1.0);
  EXPECT_NEAR(l.tau_gait_mod, l.tau_gait, kTol);
  EXPECT_NEAR(l.tau_act, beta * l.tau_sts_mod + (1.0 - beta) * l.tau_gait_mod, kTol);
  // Scaled by mass and the level of assistance in use.
  EXPECT_NEAR(l.tau_scaled_Nm, l.tau_act * 80.0 * o.loa, kTol);
  EXPECT_NEAR(r.tau_scaled_Nm, r.tau_act * 80.0 * o.loa, kTol);
}

TEST(ReplayRun, LevelOfAssistanceRampsFromZeroAtTheMaximumRate) {
  const auto log = PoseLog(Pose{}, 100);
  Replay replay(log, kDefaults, Options(70.0, 0.6));
  const double step = kDefaults[ParamId::kOutLoaRateMax] * test::kDt_s;  // 0.1/s * 4 ms
  for (std::size_t i = 0; i < log.rows; ++i) {
    const auto& o = replay.Step(i);
    ASSERT_NEAR(o.loa, step * static_cast<double>(i + 1), 1e-12) << "row " << i;
    ASSERT_EQ(o.loa_target, 0.6);
  }
}

TEST(ReplayRun, SettleStartsTheFirstRowAtTheRequestedLevel) {
  const auto log = PoseLog(Pose{}, 10);
  Replay replay(log, kDefaults, Options(70.0, 0.6, /*settle=*/true));
  EXPECT_EQ(replay.settle_ticks(), 1750u);  // (0.6 / 0.1 s + 1 s) / 4 ms
  const auto& o = replay.Step(0);
  EXPECT_EQ(o.loa, 0.6);
  // The 5 Hz filter has settled on the held pose: filtered == scaled.
  EXPECT_NEAR(o.side[0].tau_filtered_Nm, o.side[0].tau_scaled_Nm, 1e-9);
}

// Heel strikes given by the log, thighs 0.2 rad apart.
InputLog StrikeLog(double thigh_l, double thigh_r, int strike_row, int rows) {
  std::vector<std::string> cols = {"time_s",        "thigh_l_rad",     "thigh_r_rad",
                                   "torso_rad",     "hip_vel_l_rad_s", "hip_vel_r_rad_s",
                                   "heel_strike_l", "heel_strike_r"};
  auto value = [&](const std::string& c, int i) -> std::string {
    if (c == "thigh_l_rad") return test::Num(thigh_l);
    if (c == "thigh_r_rad") return test::Num(thigh_r);
    if (c == "heel_strike_l") return i == strike_row ? "1" : "0";
    return "0";
  };
  return ParseInputLog(MakeLog(cols, rows, value), "strikes.csv", {});
}

TEST(ReplayRun, AGivenHeelStrikeSetsAlphaFromTheInterThighAngle) {
  const auto log = StrikeLog(0.3, 0.1, 10, 30);
  Replay replay(log, kDefaults, Options(70.0, 1.0));
  for (std::size_t i = 0; i < log.rows; ++i) {
    const auto& o = replay.Step(i);
    const auto& l = o.side[0];
    ASSERT_EQ(l.heel_strike, i == 10) << "row " << i;
    ASSERT_FALSE(o.side[1].heel_strike);
    // alpha = sigma(|0.2|; -25, -5) = sigma at its midpoint = 0.5; 1 - 0.8 * 0.5 = 0.6.
    const double alpha = i >= 10 ? 0.5 : 0.0;
    ASSERT_NEAR(l.alpha, alpha, kTol) << "row " << i;
    ASSERT_NEAR(l.attenuation, 1.0 - 0.8 * alpha, kTol);
    ASSERT_EQ(o.side[1].alpha, 0.0);
    // hip 0.3: tau_gait = 0.5 * 1.2 * (0.05 - 0.3) = -0.15, extension: attenuated.
    ASSERT_NEAR(l.tau_gait, -0.15, kTol);
    ASSERT_NEAR(l.tau_gait_mod, (1.0 - 0.8 * alpha) * -0.15, kTol);
  }
}

TEST(ReplayRun, AThighOutsideTheSafeguardRangeAtTheStrikeGivesNoAttenuation) {
  const auto log = StrikeLog(0.6, 0.4, 5, 10);  // 0.6 rad > descent.thigh_max 0.52
  Replay replay(log, kDefaults, Options(70.0, 1.0));
  for (std::size_t i = 0; i < log.rows; ++i) {
    const auto& o = replay.Step(i);
    ASSERT_EQ(o.side[0].heel_strike, i == 5);
    ASSERT_EQ(o.side[0].alpha, 0.0);
  }
}

TEST(ReplayRun, NanAsFaultLatchesTheNonFiniteInputFaultAndRampsToZero) {
  auto nan_torso = [](const std::string& c, int i) -> std::string {
    return c == "torso_rad" && i == 300 ? "nan" : "";
  };
  const auto log = PoseLog(Pose{}, 400, {}, nan_torso);
  Replay replay(log, kDefaults, Options(70.0, 0.5, true));
  const std::size_t ramp_ticks =
      static_cast<std::size_t>(kDefaults[ParamId::kSafetyFaultRamp] / test::kDt_s);  // 50
  for (std::size_t i = 0; i < log.rows; ++i) {
    const auto& o = replay.Step(i);
    ASSERT_EQ(o.fault, i < 300 ? ctl::Fault::kNone : ctl::Fault::kNonFiniteInput) << "row " << i;
    if (i < 300) {
      ASSERT_NE(o.side[0].tau_cmd_Nm, 0.0);
    }
    if (i > 300 + ramp_ticks) {
      ASSERT_EQ(o.side[0].tau_cmd_Nm, 0.0) << "row " << i;
    }
  }
}

TEST(ReplayRun, NanAsFaultInAGivenVelocityLatchesTheSameFault) {
  auto nan_vel = [](const std::string& c, int i) -> std::string {
    return c == "hip_vel_r_rad_s" && i == 3 ? "nan" : "";
  };
  const auto log = PoseLog(Pose{}, 6, {}, nan_vel);
  Replay replay(log, kDefaults, Options(70.0, 1.0));
  for (std::size_t i = 0; i < log.rows; ++i) {
    EXPECT_EQ(replay.Step(i).fault, i < 3 ? ctl::Fault::kNone : ctl::Fault::kNonFiniteInput);
  }
}

TEST(ReplayRun, EstopColumnLatchesTheEstopFault) {
  auto estop = [](const std::string& c, int i) -> std::string {
    return c == "estop" ? (i >= 4 ? "1" : "0") : "";
  };
  const auto log = PoseLog(Pose{}, 6, {"estop"}, estop);
  Replay replay(log, kDefaults, Options(70.0, 1.0));
  for (std::size_t i = 0; i < log.rows; ++i) {
    EXPECT_EQ(replay.Step(i).fault, i < 4 ? ctl::Fault::kNone : ctl::Fault::kEstop);
  }
}

TEST(ReplayRun, AHeldThighSampleGoesStaleAfterTheTimeout) {
  auto held = [](const std::string& c, int i) -> std::string {
    return c == "thigh_l_valid" ? (i >= 10 ? "0" : "1") : "";
  };
  const auto log = PoseLog(Pose{}, 20, {"thigh_l_valid"}, held);
  Replay replay(log, kDefaults, Options(70.0, 1.0));
  // Last fresh sample at row 9; stale once more than 20 ms old: row 15 (24 ms).
  for (std::size_t i = 0; i < log.rows; ++i) {
    EXPECT_EQ(replay.Step(i).fault, i < 15 ? ctl::Fault::kNone : ctl::Fault::kImuStaleLeft)
        << "row " << i;
  }
}

TEST(ReplayRun, RefusesAMassOrLevelTheControllerWouldRefuse) {
  const auto log = PoseLog(Pose{}, 3);
  EXPECT_THROW(Replay(log, kDefaults, Options(10.0, 1.0)), std::invalid_argument);
  EXPECT_THROW(Replay(log, kDefaults, Options(70.0, 1.5)), std::invalid_argument);
  auto bad = kDefaults;
  bad[ParamId::kGaitKExtLeft] = -1.0;
  EXPECT_THROW(Replay(log, bad, Options(70.0, 1.0)), std::invalid_argument);
}

// The daemon's side: run the law on gait-like inputs with a jittery clock and dropped
// samples, record every tick with the header-only writer, then replay the recording.
TEST(ReplayRun, ALogRecordedWithTheWriterReplaysBitForBit) {
  ctl::ParamSet params = kDefaults;
  params[ParamId::kOutTorqueLimit] = 18.0;
  ctl::Controller daemon(250.0, params);
  ASSERT_TRUE(daemon.SetBodyMass(63.5));
  daemon.RequestLoa(0.8, params[ParamId::kOutLoaRateMax]);
  bool lowered = false;

  char buf[4096];
  std::string text(buf, FormatRecordHeader(250.0, buf, sizeof buf));
  ASSERT_FALSE(text.empty());
  std::uint64_t t_us = 3'600'000'000;  // an hour after boot
  const int kTicks = 5000;
  for (int k = 0; k < kTicks; ++k) {
    const std::uint64_t step_us = 4000 + static_cast<std::uint64_t>((k * 37) % 7) * 20 - 60;
    t_us += step_us;
    const double t = static_cast<double>(k) * 0.004;
    ctl::ControllerInput in = SyntheticGait(t, t_us, 0.03);
    for (std::size_t s = 0; s < 2; ++s)
      in.thigh[s].valid =
          (k % 97) != static_cast<int>(13 + 40 * s);  // a dropped sample now and then
    const double dt_s = static_cast<double>(step_us) * 1e-6;
    // The console changes the level mid-session, between two ticks.
    if (k == 3000) lowered = !daemon.RequestLoa(0.35, 0.05).refused;
    const LoaRequest loa{daemon.loa_target(), daemon.loa_rate_per_s()};
    const auto out = daemon.Tick(in, dt_s);
    LawEvents ev;
    ev.mass_kg = 63.5;
    const std::size_t n = FormatRecordRow(in, dt_s, loa, ev, out, buf, sizeof buf);
    ASSERT_GT(n, 0u);
    text.append(buf, n);
  }

  const auto log = ParseInputLog(text, "recorded.csv", {});
  ASSERT_EQ(log.rows, static_cast<std::size_t>(kTicks));
  EXPECT_TRUE(log.rate_declared);
  EXPECT_EQ(log.rate_hz, 250.0);
  ASSERT_TRUE(lowered);
  ASSERT_TRUE(log.has_loa());
  // The level comes from the log's columns: the options' 1.0 is not used.
  Replay replay(log, params, Options(63.5, 1.0));
  std::size_t strikes = 0;
  for (std::size_t i = 0; i < log.rows; ++i) {
    const auto& o = replay.Step(i);
    strikes += o.side[0].heel_strike;
    if (i == 2999) {
      ASSERT_EQ(o.loa_target, 0.8);
    }
    if (i == 3000) {
      ASSERT_EQ(o.loa_target, 0.35);
    }
    ASSERT_EQ(o.side[0].tau_cmd_Nm, log.recorded_tau_cmd_Nm[0][i]) << "row " << i;
    ASSERT_EQ(o.side[1].tau_cmd_Nm, log.recorded_tau_cmd_Nm[1][i]) << "row " << i;
  }
  EXPECT_GT(strikes, 5u);  // the detector ran (the round trip covers it)
  EXPECT_EQ(replay.controller().fault(), ctl::Fault::kNone);
}

// The daemon's other calls into the law, done here in the daemon's order with the shared
// cross-fade: two live parameter sets while assisting (the second interrupts the first's
// fade), a Stop (its level request, then Reset after the ramp), a set applied at once and
// a new mass while stopped, a Start, a fault raised from outside, a clear, a frozen ramp,
// an e-stop and its clear. Recorded with the writer (rows and the sidecar's sets), the
// replay reproduces every commanded torque; without the recorded events it does not.
TEST(ReplayRun, ALogWithParameterChangesStopsAndFaultsReplaysBitForBit) {
  const ctl::ParamSet p1 = kDefaults;
  ctl::ParamSet p2 = p1, p3 = p1, p4 = p1;
  p2[ParamId::kGaitKExtLeft] = 2.4;
  p2[ParamId::kGaitKFlexRight] = 0.7;
  p3[ParamId::kGaitKExtLeft] = 0.6;
  p3[ParamId::kOutLoaRateMax] = 0.05;  // lowers the rate of the request in use
  p4 = p3;
  p4[ParamId::kOutTorqueCutoff] = 3.0;  // not live: applied at once, while stopped
  const double kMax = p1[ParamId::kOutLoaRateMax];

  ctl::Controller law(250.0, p1);
  ParamCrossfade fade(p1);
  std::uint64_t version = 1;
  char buf[kMaxParamRecordChars];
  std::string sets(buf, FormatParamRecord(1, -1.0, 0.0, p1, buf, sizeof buf));
  std::string text(buf, FormatRecordHeader(250.0, buf, sizeof buf));
  bool reset_pending = false;
  int stop_ticks = -1;
  std::uint64_t t_us = 1'000'000;
  const int kTicks = 6000;
  std::vector<int> resets, clears;
  for (int k = 0; k < kTicks; ++k) {
    const std::uint64_t step_us = 4000 + static_cast<std::uint64_t>((k * 29) % 5) * 30 - 60;
    t_us += step_us;
    const double dt_s = static_cast<double>(step_us) * 1e-6;
    const double t = static_cast<double>(k) * 0.004;
    ctl::ControllerInput in = SyntheticGait(t, t_us, 0.03);
    in.estop = k == 5200;

    LawEvents ev;
    ev.law_reset = reset_pending;
    reset_pending = false;
    if (ev.law_reset) resets.push_back(k);
    auto apply = [&](const ctl::ParamSet& p, double crossfade_s) {
      if (crossfade_s > 0.0) {
        fade.Begin(p, crossfade_s);
      } else {
        fade.ApplyAtOnce(p, &law);
      }
      ++version;
      sets.append(buf, FormatParamRecord(version, static_cast<double>(t_us) * 1e-6, crossfade_s, p,
                                         buf, sizeof buf));
    };
    // Supervision first (a fault from outside), then one command, as the daemon does.
    if (k == 3500) {
      law.RaiseFault(ctl::Fault::kActuatorReplyLost);
      ev.fault_raised = ctl::Fault::kActuatorReplyLost;
    }
    ev.ramp_frozen = k >= 4300 && k < 4500;
    law.FreezeRamp(ev.ramp_frozen);
    if (k == 0) law.RequestLoa(0.8, kMax);     // Start
    if (k == 1500) apply(p2, 0.5);             // live, while assisting
    if (k == 1560) apply(p3, 0.5);             // interrupts the fade
    if (k == 2200) law.RequestLoa(0.0, kMax);  // Stop: the 0.5 s ramp begins
    if (k == 2500) apply(p4, 0.0);             // while stopped: at once
    if (k == 2510) {
      ASSERT_TRUE(law.SetBodyMass(82.0));  // a new participant's mass
    }
    if (k == 2600) law.RequestLoa(0.6, 0.04);  // Start
    if (k == 3700 || k == 5300) {
      law.ClearFault();
      ev.fault_clear = true;
      clears.push_back(k);
    }
    if (k == 3800 || k == 5400) law.RequestLoa(0.5, 0.05);  // Start again
    fade.Step(dt_s, &law);
    if (k == 1580) {
      // Mid-fade: the law runs a blend of p2's and p3's stiffness.
      ASSERT_NE(law.params()[ParamId::kGaitKExtLeft], p2[ParamId::kGaitKExtLeft]);
      ASSERT_NE(law.params()[ParamId::kGaitKExtLeft], p3[ParamId::kGaitKExtLeft]);
    }
    ev.param_version = version;
    ev.mass_kg = law.body_mass_kg();
    const LoaRequest loa{law.loa_target(), law.loa_rate_per_s() > 0.0
                                               ? law.loa_rate_per_s()
                                               : law.params()[ParamId::kOutLoaRateMax]};
    const auto out = law.Tick(in, dt_s);
    const std::size_t n = FormatRecordRow(in, dt_s, loa, ev, out, buf, sizeof buf);
    ASSERT_GT(n, 0u);
    text.append(buf, n);
    // After the tick: the end of the Stop's ramp resets the law (for the next row).
    if (k == 2200) stop_ticks = 125;
    if (stop_ticks > 0 && --stop_ticks == 0) {
      law.Reset();
      reset_pending = true;
    }
  }
  ASSERT_EQ(resets, std::vector<int>{2325});
  ASSERT_EQ(clears, (std::vector<int>{3700, 5300}));

  const auto log = ParseInputLog(text, "recorded.csv", {});
  ASSERT_EQ(log.rows, static_cast<std::size_t>(kTicks));
  ASSERT_TRUE(log.has_param_version());
  const auto recorded = ParseRecordedParams(sets, "recorded.csv.params.jsonl");
  ASSERT_EQ(recorded.sets.size(), 4u);
  const auto schedule = ResolveParamSchedule(log, recorded);
  ASSERT_EQ(schedule.initial->version, 1u);
  ASSERT_EQ(schedule.changes.size(), 3u);
  EXPECT_EQ(schedule.changes[0].row, 1500u);
  EXPECT_EQ(schedule.changes[2].crossfade_s, 0.0);

  auto replay_all = [&](const InputLog& g, const std::vector<ParamChange>* changes) {
    RunOptions o = Options(70.0, 1.0);
    o.param_changes = changes;
    Replay replay(g, p1, o);
    std::size_t first_diff = g.rows;
    for (std::size_t i = 0; i < g.rows; ++i) {
      const auto& out = replay.Step(i);
      for (std::size_t s = 0; s < 2; ++s) {
        if (out.side[s].tau_cmd_Nm != g.recorded_tau_cmd_Nm[s][i] && first_diff == g.rows)
          first_diff = i;
      }
    }
    return first_diff;
  };
  EXPECT_EQ(replay_all(log, &schedule.changes), log.rows) << "bit for bit, every row";
  double peak = 0.0;
  for (double v : log.recorded_tau_cmd_Nm[0]) peak = std::max(peak, std::abs(v));
  EXPECT_GT(peak, 5.0) << "real torque in the log";
  // Each kind of recorded event matters: leaving it out changes the torque.
  EXPECT_EQ(replay_all(log, nullptr), 1500u) << "the first parameter change";
  InputLog no_reset = log;
  no_reset.law_reset.clear();
  EXPECT_EQ(replay_all(no_reset, &schedule.changes), 2325u);
  InputLog no_fault = log;
  no_fault.fault_raised.clear();
  EXPECT_EQ(replay_all(no_fault, &schedule.changes), 3500u);
  InputLog no_mass = log;
  no_mass.mass_kg.clear();  // then 70 kg throughout
  // 82 kg from row 2510, but the torque is zero until the Start at 2600 ramps it up.
  EXPECT_EQ(replay_all(no_mass, &schedule.changes), 2600u);
  InputLog no_freeze = log;
  no_freeze.ramp_frozen.clear();
  EXPECT_EQ(replay_all(no_freeze, &schedule.changes), 4300u);
}

// A level request the law clamps itself (limit 98 while its ramp runs): the daemon
// asks at the rate it allows (output.loa_rate_max of the set it applied), but the law's
// own maximum is lower, after a slower set applied at once, or while a cross-fade to a
// faster set is under way. The log carries the rate as asked and the law's limit code;
// the replay asks the same, before the tick's cross-fade step as the daemon does, so its
// law clamps the same: every limit code and torque is reproduced.
TEST(ReplayRun, ALevelRequestTheLawClampedReplaysItsLimitCode) {
  const ctl::ParamSet p1 = kDefaults;  // output.loa_rate_max 0.1 /s
  ctl::ParamSet slow = p1, fast = p1;
  slow[ParamId::kOutLoaRateMax] = 0.05;
  fast[ParamId::kOutLoaRateMax] = 0.2;

  ctl::Controller law(250.0, p1);
  ParamCrossfade fade(p1);
  std::uint64_t version = 1;
  double asked_rate = 0.0;  // the rate of the last accepted request, as the daemon asked
  auto request = [&](double target, double rate) {
    if (!law.RequestLoa(target, rate).refused) asked_rate = rate;
  };
  char buf[kMaxParamRecordChars];
  std::string sets(buf, FormatParamRecord(1, -1.0, 0.0, p1, buf, sizeof buf));
  std::string text(buf, FormatRecordHeader(250.0, buf, sizeof buf));
  std::uint64_t t_us = 2'000'000;
  const int kTicks = 1500;
  std::vector<ctl::Fault> limits;
  for (int k = 0; k < kTicks; ++k) {
    t_us += 4000;
    const double dt_s = 0.004;
    const double t = static_cast<double>(k) * dt_s;
    ctl::ControllerInput in = SyntheticGait(t, t_us, 0.0);
    // One command a tick, then the fade's step, as the daemon does.
    if (k == 5 || k == 600) {
      const bool at_once = k == 5;  // while ready; the second while assisting
      const ctl::ParamSet& p = at_once ? slow : fast;
      if (at_once) {
        fade.ApplyAtOnce(p, &law);
      } else {
        fade.Begin(p, 0.5);
      }
      ++version;
      sets.append(buf, FormatParamRecord(version, static_cast<double>(t_us) * 1e-6,
                                         at_once ? 0.0 : 0.5, p, buf, sizeof buf));
    }
    if (k == 10) request(0.1, p1[ParamId::kOutLoaRateMax]);     // Start, the level kept before
    if (k == 650) request(0.4, fast[ParamId::kOutLoaRateMax]);  // mid-fade: above the blend's
    fade.Step(dt_s, &law);
    LawEvents ev;
    ev.param_version = version;
    const LoaRequest loa{law.loa_target(), law.loa_rate_per_s() > 0.0
                                               ? asked_rate
                                               : law.params()[ParamId::kOutLoaRateMax]};
    const auto out = law.Tick(in, dt_s);
    limits.push_back(out.limit);
    const std::size_t n = FormatRecordRow(in, dt_s, loa, ev, out, buf, sizeof buf);
    ASSERT_GT(n, 0u);
    text.append(buf, n);
  }
  // The law clamped both requests: 98 while each ramp ran (no torque limit at 0.1-0.4).
  EXPECT_EQ(limits[11], ctl::Fault::kLimitLoaRate);
  EXPECT_EQ(limits[651], ctl::Fault::kLimitLoaRate);
  EXPECT_GT(std::count(limits.begin(), limits.end(), ctl::Fault::kLimitLoaRate), 800);

  const auto log = ParseInputLog(text, "recorded.csv", {});
  ASSERT_EQ(log.rows, static_cast<std::size_t>(kTicks));
  ASSERT_TRUE(log.has_recorded_limit());
  const auto recorded = ParseRecordedParams(sets, "recorded.csv.params.jsonl");
  const auto schedule = ResolveParamSchedule(log, recorded);
  ASSERT_EQ(schedule.changes.size(), 2u);
  RunOptions o = Options(70.0, 1.0);
  o.param_changes = &schedule.changes;
  Replay replay(log, p1, o);
  for (std::size_t i = 0; i < log.rows; ++i) {
    const auto& r = replay.Step(i);
    ASSERT_EQ(static_cast<double>(r.limit), log.recorded_limit[i]) << "row " << i;
    ASSERT_EQ(r.limit, limits[i]) << "row " << i;
    ASSERT_EQ(r.side[0].tau_cmd_Nm, log.recorded_tau_cmd_Nm[0][i]) << "row " << i;
    ASSERT_EQ(r.side[1].tau_cmd_Nm, log.recorded_tau_cmd_Nm[1][i]) << "row " << i;
  }
}

// The output rows' text is the same with the row cache (a number repeated from the row
// before, or equal to its related column's in the same row, is copied) as without it,
// exactly, in both number formats. The rows below take both copy paths: tau_cmd equals
// tau_filtered, which changes every row; beta is held for 20 rows.
TEST(ReplayRun, CachedRowsAreByteIdenticalToFormattedOnes) {
  ctl::ControllerOutput o{};
  std::string plain, cached;
  OutputRowCache cache;
  std::vector<char> a(kMaxOutputRowChars * 64), b(kMaxOutputRowChars * 64);
  for (const NumberFormat f : {NumberFormat::Exact(), NumberFormat::Decimals(6)}) {
    char* pa = a.data();
    char* pb = b.data();
    cache = {};
    for (int r = 0; r < 40; ++r) {
      o.side[0].tau_filtered_Nm = 0.1 * r + 1.0 / 3.0;
      o.side[0].tau_cmd_Nm = r % 3 == 0 ? 7.25 : o.side[0].tau_filtered_Nm;  // mostly equal
      o.side[1].tau_gait = -0.01 * r;
      o.side[1].tau_gait_mod = r % 2 ? o.side[1].tau_gait : 0.5 * o.side[1].tau_gait;
      o.side[0].eta_sts_torso = o.side[1].eta_sts_torso = 1.0 / (r + 1.5);
      o.beta = r < 20 ? 0.25 : 0.125 * r;  // held, then changing
      pa = FormatOutputRow(pa, 0.004 * r, o, f);
      pb = FormatOutputRow(pb, 0.004 * r, o, f, &cache);
    }
    plain.assign(a.data(), pa);
    cached.assign(b.data(), pb);
    EXPECT_EQ(cached, plain) << "decimals " << f.decimals;
  }
  EXPECT_NE(plain.find("7.25,"), std::string::npos);
}

// loa_target / loa_rate_per_s: the request is made before row 0 and again where the pair
// changes; the level ramps toward it at the (clamped) rate, computed here tick by tick.
TEST(ReplayRun, TheLogsLoaRequestIsAppliedWhereItChanges) {
  const double rate_max = kDefaults[ParamId::kOutLoaRateMax];
  auto request = [&](int i) -> std::pair<double, double> {
    if (i < 200) return {0.05, rate_max};        // up to 0.05 in 0.5 s (at 0.1/s)
    if (i < 400) return {0.02, 0.5 * rate_max};  // down to 0.02 at half the rate
    return {0.03, 10.0};                         // up again; 10/s is clamped to the maximum
  };
  const auto log = PoseLog(Pose{}, 600, {"loa_target", "loa_rate_per_s"},
                           [&](const std::string& c, int i) -> std::string {
                             if (c == "loa_target") return test::Num(request(i).first);
                             if (c == "loa_rate_per_s") return test::Num(request(i).second);
                             return "";
                           });
  ASSERT_TRUE(log.has_loa());
  Replay replay(log, kDefaults, Options(70.0, 1.0));  // --loa 1 is not used
  double loa = 0.0;
  for (std::size_t i = 0; i < log.rows; ++i) {
    const auto& o = replay.Step(i);
    const auto [target, rate] = request(static_cast<int>(i));
    const double step = std::min(rate, rate_max) * test::kDt_s;
    loa += std::clamp(target - loa, -step, step);
    ASSERT_NEAR(o.loa, loa, kTol) << "row " << i;
    ASSERT_EQ(o.loa_target, target) << "row " << i;
    ASSERT_NEAR(o.side[0].tau_scaled_Nm, o.side[0].tau_act * 70.0 * o.loa, kTol) << "row " << i;
    if (i == 199 || i == 399) {
      EXPECT_NEAR(o.loa, target, kTol) << "reached by row " << i;
    }
  }
  EXPECT_NEAR(loa, 0.03, kTol);
  EXPECT_LT(replay.controller().loa(), 0.05 + kTol);  // never the options' level
}

// With --settle, the first row is held until the log's first requested level is reached.
TEST(ReplayRun, SettleRampsToTheLogsFirstRequest) {
  const auto log = PoseLog(Pose{}, 10, {"loa_target", "loa_rate_per_s"},
                           [&](const std::string& c, int) -> std::string {
                             if (c == "loa_target") return "0.2";
                             if (c == "loa_rate_per_s") return "0.1";
                             return "";
                           });
  Replay replay(log, kDefaults, Options(70.0, 1.0, true));
  EXPECT_EQ(replay.settle_ticks(), static_cast<std::size_t>(std::ceil((2.0 + 1.0) / 0.004)));
  EXPECT_NEAR(replay.Step(0).loa, 0.2, kTol);
}

TEST(ReplayOutput, HeaderHasTimeFirstAndEveryIntermediateWithUnits) {
  const auto names = OutputColumnNames();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "time_s");
  for (const char* want : {"hip_l_rad",
                           "hip_vel_r_rad_s",
                           "tau_ext_l_Nm_per_kg",
                           "tau_flex_r_Nm_per_kg",
                           "eta_ext_l",
                           "eta_flex_r",
                           "tau_gait_l_Nm_per_kg",
                           "tau_sts_r_Nm_per_kg",
                           "eta_sts_vel_l",
                           "eta_sts_torso_r",
                           "tau_sts_mod_l_Nm_per_kg",
                           "tau_gait_mod_r_Nm_per_kg",
                           "tau_act_l_Nm_per_kg",
                           "tau_scaled_r_Nm",
                           "tau_filtered_l_Nm",
                           "tau_cmd_r_Nm",
                           "alpha_l",
                           "attenuation_r",
                           "heel_strike_l",
                           "limit_r",
                           "beta_raw",
                           "beta",
                           "loa",
                           "fault",
                           "limit",
                           "theta_diff_rad",
                           "quiet_time_s"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  }
  std::set<std::string> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), names.size());
}

TEST(ReplayOutput, WritesExactNumbersByDefaultAndRoundedOnesOnRequest) {
  test::TempDir dir;
  const std::vector<double> values = {0.1 + 0.2,  -1.25,    0.0,   1e-7,  123456.789,
                                      -0.0000024, 2.5e-300, 1e300, -0.96, 7.0};
  {
    CsvWriter w(dir.File("exact.csv"));
    for (double v : values) w.Number(v);
    w.EndRow();
    w.Close();
    CsvWriter r(dir.File("rounded.csv"));
    r.SetFormat(NumberFormat::Decimals(6));
    for (double v : values) r.Number(v);
    r.EndRow();
    r.Close();
  }
  EXPECT_EQ(test::ReadText(dir.File("exact.csv")),
            "0.30000000000000004,-1.25,0,1e-07,123456.789,-2.4e-06,2.5e-300,1e+300,-0.96,7\n");
  EXPECT_EQ(test::ReadText(dir.File("rounded.csv")),
            "0.3,-1.25,0,0,123456.789,-0.000002,0,1.0000000000000001e+300,-0.96,7\n");
}

}  // namespace
}  // namespace exotune::replay
