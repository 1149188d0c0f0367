// exotune-design replay end to end: the real executable on hand-made logs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "replay_log.hpp"
#include "replay_test_util.hpp"

namespace exotune::replay {
namespace {

namespace ctl = exotune::controller;
using ctl::ParamId;
using test::RunDesign;

const std::vector<std::string> kWalkColumns = {"time_s",
                                               "thigh_l_rad",
                                               "thigh_r_rad",
                                               "torso_rad",
                                               "accel_normal_l_mps2",
                                               "accel_normal_r_mps2",
                                               "accel_vertical_torso_mps2",
                                               "hip_vel_l_rad_s",
                                               "hip_vel_r_rad_s",
                                               "heel_strike_l",
                                               "heel_strike_r"};

// Walking at 1 s strides: thighs in antiphase, a heel strike at each thigh's peak flexion.
std::string WalkValue(const std::string& c, int i, double amplitude) {
  const double t = i / 250.0, w = 6.283185307179586;
  const double ph = std::fmod(t, 1.0);
  if (c == "thigh_l_rad") return test::Num(0.1 + amplitude * std::sin(w * t));
  if (c == "thigh_r_rad") return test::Num(0.1 - amplitude * std::sin(w * t));
  if (c == "torso_rad") return "0.05";
  if (c == "hip_vel_l_rad_s") return test::Num(amplitude * w * std::cos(w * t));
  if (c == "hip_vel_r_rad_s") return test::Num(-amplitude * w * std::cos(w * t));
  if (c == "heel_strike_l") return i % 250 == 62 ? "1" : "0";
  if (c == "heel_strike_r") return i % 250 == 187 ? "1" : "0";
  if (c == "accel_normal_l_mps2") return ph >= 0.25 && ph < 0.26 ? "30" : "0";
  if (c == "accel_normal_r_mps2") return ph >= 0.75 && ph < 0.76 ? "30" : "0";
  return "9.81";
}

std::string WalkLog(int rows, double amplitude = 0.35,
                    const std::vector<std::string>& cols = kWalkColumns) {
  return test::MakeLog(cols, rows, [&](const std::string& c, int i) {
    return c == "note" ? std::string("x") : WalkValue(c, i, amplitude);
  });
}

bool Contains(const std::string& hay, const std::string& needle) {
  return hay.find(needle) != std::string::npos;
}

class ReplayCli : public ::testing::Test {
 protected:
  void SetUp() override { test::WriteParams(dir_.File("a.json"), ctl::ParamSet::Defaults()); }
  std::string F(const std::string& n) const { return dir_.File(n); }
  test::RunResult Replay(const std::string& log_text, std::vector<std::string> extra = {}) {
    test::WriteText(F("log.csv"), log_text);
    std::vector<std::string> args = {"replay",     "--params", F("a.json"), "--input",
                                     F("log.csv"), "--out",    F("out.csv")};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunDesign(args, dir_.File(""));
  }
  test::TempDir dir_;
};

TEST_F(ReplayCli, WritesOneRowPerInputRowWithEveryIntermediate) {
  const auto r = Replay(WalkLog(1000), {"--mass", "75", "--loa", "0.5"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto out = test::ReadCsv(F("out.csv"));
  EXPECT_EQ(out.rows(), 1000u);
  EXPECT_EQ(out.names.front(), "time_s");
  EXPECT_EQ(out.names.size(), 51u);
  EXPECT_EQ(out["time_s"][999], 999 / 250.0);
  EXPECT_NEAR(out["loa"][999], 0.1 * 0.004 * 1000, 1e-12);  // still ramping at 0.1/s
  EXPECT_EQ(out["heel_strike_l"][62], 1.0);
  EXPECT_EQ(out["heel_strike_l"][63], 0.0);
  EXPECT_TRUE(Contains(r.err, "1000 rows at 250 Hz")) << r.err;
}

TEST_F(ReplayCli, ColumnOrderAndUnknownColumnsDoNotChangeTheOutput) {
  ASSERT_EQ(Replay(WalkLog(300)).status, 0);
  const std::string canonical = test::ReadText(F("out.csv"));
  std::vector<std::string> shuffled(kWalkColumns.rbegin(), kWalkColumns.rend() - 1);
  shuffled.insert(shuffled.begin(), "time_s");
  shuffled.insert(shuffled.begin() + 3, "note");
  const auto r = Replay(WalkLog(300, 0.35, shuffled));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(test::ReadText(F("out.csv")), canonical);
}

TEST_F(ReplayCli, TheOutputIsTheSameWhateverTheNumberOfThreads) {
  const std::string log = WalkLog(20000);  // more than two chunks of 8192 rows
  ASSERT_EQ(Replay(log, {"--threads", "1"}).status, 0);
  const std::string one = test::ReadText(F("out.csv"));
  ASSERT_EQ(Replay(log, {"--threads", "3"}).status, 0);
  EXPECT_EQ(test::ReadText(F("out.csv")), one);
  EXPECT_EQ(std::count(one.begin(), one.end(), '\n'), 20001);
}

TEST_F(ReplayCli, DecimalsRoundTheNumbersAndNothingElse) {
  const std::string log = WalkLog(500);
  ASSERT_EQ(Replay(log).status, 0);
  const auto exact = test::ReadCsv(F("out.csv"));
  ASSERT_EQ(Replay(log, {"--decimals", "6"}).status, 0);
  const auto rounded = test::ReadCsv(F("out.csv"));
  ASSERT_EQ(rounded.names, exact.names);
  for (const auto& name : exact.names) {
    for (std::size_t i = 0; i < exact.rows(); ++i) {
      ASSERT_NEAR(rounded[name][i], exact[name][i], 5e-7) << name << " row " << i;
    }
  }
}

TEST_F(ReplayCli, WithoutParamsItUsesTheDefaultsAndSaysSo) {
  test::WriteText(F("log.csv"), WalkLog(10));
  const auto r = RunDesign({"replay", "--input", F("log.csv"), "--out", F("out.csv")}, F(""));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "defaults")) << r.err;
}

// A log with the LoA request columns: the level follows them; --loa is ignored, saying so.
TEST_F(ReplayCli, LoaColumnsOverrideLoaWithANoteAndBadOnesExitWith2) {
  std::vector<std::string> cols = kWalkColumns;
  cols.insert(cols.end(), {"loa_target", "loa_rate_per_s"});
  auto log = [&](const std::string& bad_rate) {
    return test::MakeLog(cols, 500, [&](const std::string& c, int i) {
      if (c == "loa_target") return std::string(i < 250 ? "0.3" : "0.02");
      if (c == "loa_rate_per_s") return i == 400 && !bad_rate.empty() ? bad_rate : "0.1";
      return WalkValue(c, i, 0.35);
    });
  };
  auto r = Replay(log(""), {"--loa", "0.9"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "--loa is ignored")) << r.err;
  const auto out = test::ReadCsv(F("out.csv"));
  EXPECT_NEAR(out["loa"][249], 0.1 * 0.004 * 250, 1e-12);       // ramping up to 0.3
  EXPECT_NEAR(out["loa"][299], 0.1 - 0.1 * 0.004 * 50, 1e-12);  // now ramping down to 0.02
  EXPECT_EQ(out["loa_target"][249], 0.3);
  EXPECT_EQ(out["loa_target"][250], 0.02);
  r = Replay(log(""));
  EXPECT_FALSE(Contains(r.err, "--loa")) << r.err;
  r = Replay(log("0"));
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "line 402, column 'loa_rate_per_s': ramp rate must be positive"))
      << r.err;
}

TEST_F(ReplayCli, MissingColumnExitsWith2AndNamesIt) {
  std::vector<std::string> cols = kWalkColumns;
  cols.erase(cols.begin() + 3);  // torso_rad
  const auto r = Replay(WalkLog(10, 0.35, cols));
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "column 'torso_rad': missing required column")) << r.err;
}

TEST_F(ReplayCli, NonMonotonicTimeExitsWith2AndNamesTheLine) {
  std::string text = WalkLog(10);
  test::SetField(text, 7, 0, "0.001");
  const auto r = Replay(text);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "line 7, column 'time_s': time does not increase")) << r.err;
}

TEST_F(ReplayCli, VaryingRateExitsWith2AndNamesTheLine) {
  std::string text = WalkLog(100);
  for (std::size_t line = 62; line <= 101; ++line) {  // rows 60 on at 125 Hz
    test::SetField(text, line, 0, test::Num(59 / 250.0 + static_cast<double>(line - 61) / 125.0));
  }
  const auto r = Replay(text);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "line 62, column 'time_s': varying rate")) << r.err;
}

TEST_F(ReplayCli, NonFiniteValueExitsWith2AndNamesRowAndColumn) {
  std::string text = WalkLog(10);
  test::SetField(text, 5, 4, "-inf");  // accel_normal_l_mps2
  const auto r = Replay(text);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "line 5, column 'accel_normal_l_mps2': non-finite value -inf"))
      << r.err;
}

TEST_F(ReplayCli, NanAsFaultReplaysTheFaultTheDeviceWouldLatch) {
  std::string text = WalkLog(100);
  test::SetField(text, 42, 1, "nan");  // thigh_l_rad at row 40
  const auto r = Replay(text, {"--nan-as-fault"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(Contains(r.err, "non-finite sensor value (32) latched at line 42")) << r.err;
  const auto out = test::ReadCsv(F("out.csv"));
  EXPECT_EQ(out["fault"][39], 0.0);
  EXPECT_EQ(out["fault"][40], 32.0);
  EXPECT_EQ(out["fault"][99], 32.0);
}

TEST_F(ReplayCli, BadUsageExitsWith2) {
  EXPECT_EQ(RunDesign({"replay", "--out", F("out.csv")}, F("")).status, 2);  // no --input
  test::WriteText(F("log.csv"), WalkLog(10));
  EXPECT_EQ(
      RunDesign({"replay", "--input", F("log.csv"), "--out", F("o.csv"), "--bogus"}, F("")).status,
      2);
  EXPECT_EQ(
      RunDesign({"replay", "--input", F("log.csv"), "--out", F("o.csv"), "--mass", "5"}, F(""))
          .status,
      2);
}

TEST_F(ReplayCli, CheckRecordedFailsWhenTheLogsTorquesAreNotReproduced) {
  std::vector<std::string> cols = kWalkColumns;
  cols.insert(cols.end(), {"tau_cmd_l_Nm", "tau_cmd_r_Nm"});
  const std::string text = test::MakeLog(cols, 50, [](const std::string& c, int i) {
    return c.rfind("tau_cmd", 0) == 0 ? std::string("1") : WalkValue(c, i, 0.35);
  });
  const auto r = Replay(text, {"--check-recorded"});
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(Contains(r.err, "differ from the replay from line 2")) << r.err;
}

class ReplayCompareCli : public ReplayCli {
 protected:
  // Compare the defaults (A) with `b` on `log`; the summary JSON, or null if unreadable.
  nlohmann::json Compare(const std::string& log, const ctl::ParamSet& b, test::RunResult* r) {
    test::WriteParams(F("b.json"), b);
    *r = Replay(log, {"--compare", F("b.json"), "--summary-json", F("summary.json"), "--mass", "40",
                      "--loa", "0.5", "--settle"});
    return nlohmann::json::parse(test::ReadText(F("summary.json")), nullptr, false);
  }
};

TEST_F(ReplayCompareCli, TheSameProfileTwiceGivesIdenticalSummaries) {
  test::RunResult r;
  const auto s = Compare(WalkLog(2500, 0.2), ctl::ParamSet::Defaults(), &r);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* side : {"left", "right"}) {
    EXPECT_EQ(s[side]["a"], s[side]["b"]) << side;
    EXPECT_NEAR(s[side]["cosine_similarity"].get<double>(), 1.0, 1e-12);
    EXPECT_EQ(s[side]["a"]["strides"], 9);  // 10 strikes in 10 s
  }
  EXPECT_EQ(s["strides_from"], "heel_strike columns");
  EXPECT_TRUE(Contains(r.out, "cosine similarity")) << r.out;
}

TEST_F(ReplayCompareCli, DoubledSpringsDoubleTorquePeaksAndWork) {
  // Every law torque is linear in the stiffnesses, and nothing clips at this mass, level
  // and amplitude: B's commanded torque is exactly twice A's.
  auto b = ctl::ParamSet::Defaults();
  for (ParamId id : {ParamId::kGaitKExtLeft, ParamId::kGaitKExtRight, ParamId::kGaitKFlexLeft,
                     ParamId::kGaitKFlexRight, ParamId::kStsKLeft, ParamId::kStsKRight}) {
    b[id] *= 2.0;
  }
  test::RunResult r;
  const auto s = Compare(WalkLog(2500, 0.2), b, &r);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* side : {"left", "right"}) {
    const auto& a = s[side]["a"];
    const auto& bb = s[side]["b"];
    EXPECT_LT(a["peak_ext_Nm"].get<double>(), 0.0);
    EXPECT_GT(a["peak_flex_Nm"].get<double>(), 0.0);
    EXPECT_LT(bb["peak_flex_Nm"].get<double>(), 22.0);
    for (const char* k : {"peak_ext_Nm", "peak_flex_Nm", "pos_work_J_per_stride",
                          "neg_work_J_per_stride", "pos_work_J", "neg_work_J"}) {
      EXPECT_NEAR(bb[k].get<double>(), 2.0 * a[k].get<double>(),
                  1e-9 * std::abs(a[k].get<double>()))
          << side << " " << k;
    }
    EXPECT_NEAR(s[side]["cosine_similarity"].get<double>(), 1.0, 1e-12);
  }
  const auto out = test::ReadCsv(F("out.csv"));
  ASSERT_EQ(out.rows(), 2500u);
  for (std::size_t i = 0; i < out.rows(); ++i) {
    ASSERT_NEAR(out["b_tau_cmd_l_Nm"][i], 2.0 * out["a_tau_cmd_l_Nm"][i], 1e-9);
    ASSERT_NEAR(out["b_power_r_W"][i], 2.0 * out["a_power_r_W"][i], 1e-9);
    ASSERT_NEAR(out["a_power_l_W"][i], out["a_tau_cmd_l_Nm"][i] * out["hip_vel_l_rad_s"][i], 1e-9);
  }
}

TEST_F(ReplayCompareCli, SwitchedOffSpringsGiveZeroTorqueAndNoSimilarity) {
  auto b = ctl::ParamSet::Defaults();
  for (ParamId id : {ParamId::kGaitKExtLeft, ParamId::kGaitKExtRight, ParamId::kGaitKFlexLeft,
                     ParamId::kGaitKFlexRight, ParamId::kStsKLeft, ParamId::kStsKRight}) {
    b[id] = 0.0;
  }
  test::RunResult r;
  const auto s = Compare(WalkLog(500, 0.2), b, &r);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(s["left"]["b"]["peak_ext_Nm"], 0.0);
  EXPECT_EQ(s["left"]["b"]["pos_work_J"], 0.0);
  EXPECT_TRUE(s["left"]["cosine_similarity"].is_null());  // NaN: B is all zero
}

// A walking log whose param_version goes from 1 to 2 at row 500, and its sidecar: version
// 1 the table's defaults, version 2 twice the extension stiffness, cross-faded over 0.5 s.
class RecordedParamsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    v2_[ParamId::kGaitKExtLeft] = 2.0 * v1_[ParamId::kGaitKExtLeft];
    v2_[ParamId::kGaitKExtRight] = 2.0 * v1_[ParamId::kGaitKExtRight];
    test::WriteParams(F("v1.json"), v1_);
    test::WriteParams(F("v2.json"), v2_);
    std::vector<std::string> cols = kWalkColumns;
    cols.push_back("param_version");
    test::WriteText(F("log.csv"), test::MakeLog(cols, 1000, [&](const std::string& c, int i) {
                      if (c == "param_version") return std::string(i < 500 ? "1" : "2");
                      return WalkValue(c, i, 0.35);
                    }));
    test::WriteText(F("log.csv.params.jsonl"), Set(1, -1.0, 0.0, v1_) + Set(2, 2.0, 0.5, v2_));
  }
  static std::string Set(std::uint64_t v, double t_s, double fade_s, const ctl::ParamSet& p) {
    char buf[kMaxParamRecordChars];
    return std::string(buf, FormatParamRecord(v, t_s, fade_s, p, buf, sizeof buf));
  }
  std::string F(const std::string& n) const { return dir_.File(n); }
  test::RunResult Run(const std::string& out, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"replay", "--input", F("log.csv"), "--out", F(out)};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunDesign(args, dir_.File(""));
  }
  ctl::ParamSet v1_ = ctl::ParamSet::Defaults(), v2_ = v1_;
  test::TempDir dir_;
};

// Without --params the recorded sets are followed: version 1, then a cross-fade to
// version 2 from row 500 over 125 ticks; with --params the profile is used throughout
// (a note names the change not applied), unless --follow-recorded-params.
TEST_F(RecordedParamsCli, TheRecordedChangeIsFollowedUnlessAProfileIsGiven) {
  const auto follow = Run("follow.csv");
  ASSERT_EQ(follow.status, 0) << follow.err;
  EXPECT_TRUE(Contains(follow.err, "the recording's version 1, then 1 recorded change(s)"))
      << follow.err;
  EXPECT_FALSE(Contains(follow.err, "table's defaults")) << follow.err;
  const auto out = test::ReadCsv(F("follow.csv"));
  // The extension spring's stiffness the law used: tau_ext / (theta_ext_eq - hip).
  const double eq = v1_[ParamId::kGaitThetaExtEqLeft];
  auto k_ext = [&](std::size_t i) {
    return out["tau_ext_l_Nm_per_kg"][i] / (eq - out["hip_l_rad"][i]);
  };
  const double k1 = v1_[ParamId::kGaitKExtLeft], k2 = v2_[ParamId::kGaitKExtLeft];
  std::size_t blended = 0, checked = 0;
  for (std::size_t i = 0; i < out.rows(); ++i) {
    if (out["hip_l_rad"][i] < eq + 0.05) continue;  // the spring is silent or tiny
    ++checked;
    const double k = k_ext(i);
    if (i < 500) {
      EXPECT_NEAR(k, k1, 1e-9) << "row " << i;
    }
    if (i >= 625) {
      EXPECT_NEAR(k, k2, 1e-9) << "row " << i;
    }
    if (i >= 500 && i < 624) {
      EXPECT_GT(k, k1 + 1e-6) << "row " << i;
      EXPECT_LT(k, k2 - 1e-6) << "row " << i;
      // The blend's weight is the time faded so far over 0.5 s (the rows' 1/250 s).
      EXPECT_NEAR(k, k1 + (k2 - k1) * static_cast<double>(i - 499) * 0.004 / 0.5, 1e-9);
      ++blended;
    }
  }
  EXPECT_GT(checked, 300u);
  EXPECT_GT(blended, 20u);

  const auto fixed = Run("fixed.csv", {"--params", F("v1.json")});
  ASSERT_EQ(fixed.status, 0) << fixed.err;
  EXPECT_TRUE(Contains(fixed.err,
                       "records 1 parameter change(s) (the first on line 502); not "
                       "applied"))
      << fixed.err;
  const auto a = test::ReadCsv(F("fixed.csv"));
  for (std::size_t i = 0; i < 500; ++i) ASSERT_EQ(a["tau_cmd_l_Nm"][i], out["tau_cmd_l_Nm"][i]);
  EXPECT_NE(a["tau_cmd_l_Nm"], out["tau_cmd_l_Nm"]);

  const auto on_top = Run("on_top.csv", {"--params", F("v1.json"), "--follow-recorded-params"});
  ASSERT_EQ(on_top.status, 0) << on_top.err;
  EXPECT_EQ(test::ReadText(F("on_top.csv")), test::ReadText(F("follow.csv")));
  // --compare: B (version 2 throughout) does not follow; A does.
  const auto cmp = Run("cmp.csv", {"--compare", F("v2.json")});
  ASSERT_EQ(cmp.status, 0) << cmp.err;
  const auto c = test::ReadCsv(F("cmp.csv"));
  EXPECT_EQ(c["a_tau_cmd_l_Nm"], out["tau_cmd_l_Nm"]);
  EXPECT_NE(c["b_tau_cmd_l_Nm"], out["tau_cmd_l_Nm"]);
  EXPECT_NEAR(c["b_tau_cmd_l_Nm"][900], out["tau_cmd_l_Nm"][900], 1e-6)
      << "long after the fade, A runs B's set (the same torque once the filters forget)";
}

TEST_F(RecordedParamsCli, AMissingSidecarIsAnErrorThatSaysWhatToDo) {
  std::filesystem::rename(F("log.csv.params.jsonl"), F("elsewhere.jsonl"));
  const auto r = Run("out.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, F("log.csv.params.jsonl") + ": cannot open the parameter sets"))
      << r.err;
  EXPECT_TRUE(Contains(r.err, "--recorded-params FILE")) << r.err;
  const auto named = Run("out.csv", {"--recorded-params", F("elsewhere.jsonl")});
  EXPECT_EQ(named.status, 0) << named.err;
  // A profile throughout needs no sidecar.
  EXPECT_EQ(Run("out.csv", {"--params", F("v1.json")}).status, 0);
}

TEST_F(RecordedParamsCli, AVersionTheSidecarLacksNamesTheLogsLineAndColumn) {
  test::WriteText(F("log.csv.params.jsonl"), Set(1, -1.0, 0.0, v1_) + Set(3, 2.0, 0.5, v2_));
  const auto r = Run("out.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, "log.csv line 502, column 'param_version': version 2 is not in " +
                                  F("log.csv.params.jsonl")))
      << r.err;
}

TEST_F(RecordedParamsCli, AMalformedSidecarNamesItsLine) {
  test::WriteText(F("log.csv.params.jsonl"),
                  Set(1, -1.0, 0.0, v1_) + "{\"version\": 2, \"params\": {\n");
  const auto r = Run("out.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(r.err, F("log.csv.params.jsonl") + " line 2: not a JSON object")) << r.err;
}

TEST_F(RecordedParamsCli, FollowingNeedsAParamVersionColumn) {
  test::WriteText(F("plain.csv"), WalkLog(300));
  const auto r = RunDesign({"replay", "--input", F("plain.csv"), "--out", F("out.csv"), "--params",
                            F("v1.json"), "--follow-recorded-params"},
                           dir_.File(""));
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(Contains(
      r.err, "--follow-recorded-params: " + F("plain.csv") + " has no param_version column"))
      << r.err;
  // A log without the column replays as it always did: --params, or the table's defaults.
  const auto old =
      RunDesign({"replay", "--input", F("plain.csv"), "--out", F("out.csv")}, dir_.File(""));
  EXPECT_EQ(old.status, 0) << old.err;
  EXPECT_TRUE(Contains(old.err, "using the parameter table's defaults")) << old.err;
}

}  // namespace
}  // namespace exotune::replay
