// Reading replay logs: the format's rules and every error naming its line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "replay_input.hpp"
#include "replay_test_util.hpp"

namespace exotune::replay {
namespace {

using test::MakeLog;

const std::vector<std::string> kMinimal = {"time_s",
                                           "thigh_l_rad",
                                           "thigh_r_rad",
                                           "torso_rad",
                                           "accel_normal_l_mps2",
                                           "accel_normal_r_mps2",
                                           "accel_vertical_torso_mps2"};

std::string Pose(const std::string& c, int i) {
  if (c == "thigh_l_rad") return test::Num(0.1 + 0.001 * i);
  if (c == "thigh_r_rad") return test::Num(-0.2);
  if (c == "torso_rad") return "0.05";
  if (c == "accel_vertical_torso_mps2") return "9.81";
  return "0";
}

// The InputError of parsing `text`, or a failure if it parses.
InputError ErrorOf(const std::string& text, ReadOptions o = {}) {
  try {
    ParseInputLog(text, "log.csv", o);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "parsed without error";
  return InputError("", 0, "");
}

TEST(ReplayInput, ReadsTheRequiredColumnsAndTakesTheRateFromTime) {
  const auto log = ParseInputLog(MakeLog(kMinimal, 5, Pose), "log.csv", {});
  EXPECT_EQ(log.rows, 5u);
  EXPECT_EQ(log.rate_hz, 250.0);  // exactly: rounded to 1 mHz
  EXPECT_EQ(log.first_data_line, 2u);
  EXPECT_DOUBLE_EQ(log.thigh_rad[0][3], 0.103);
  EXPECT_DOUBLE_EQ(log.thigh_rad[1][3], -0.2);
  EXPECT_DOUBLE_EQ(log.torso_rad[4], 0.05);
  EXPECT_FALSE(log.has_hip_vel(0));
  EXPECT_FALSE(log.has_heel_strike(1));
  EXPECT_TRUE(log.dt_s.empty());
}

TEST(ReplayInput, AcceptsColumnsInAnyOrderAndIgnoresUnknownOnes) {
  const std::vector<std::string> shuffled = {
      "time_s",        "note",        "accel_vertical_torso_mps2",
      "torso_rad",     "thigh_r_rad", "accel_normal_r_mps2",
      "force_plate_N", "thigh_l_rad", "accel_normal_l_mps2"};
  auto value = [](const std::string& c, int i) {
    return c == "note" ? std::string("walk") : c == "force_plate_N" ? "700" : Pose(c, i);
  };
  const auto a = ParseInputLog(MakeLog(kMinimal, 6, Pose), "a", {});
  const auto b = ParseInputLog(MakeLog(shuffled, 6, value), "b", {});
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_EQ(a.thigh_rad[s], b.thigh_rad[s]);
    EXPECT_EQ(a.accel_normal_mps2[s], b.accel_normal_mps2[s]);
  }
  EXPECT_EQ(a.torso_rad, b.torso_rad);
  EXPECT_EQ(a.accel_vertical_torso_mps2, b.accel_vertical_torso_mps2);
}

TEST(ReplayInput, SkipsCommentsBeforeTheHeaderAndReadsCrlf) {
  std::string text =
      "# exotune-controller --record-inputs\n# mass_kg=70\n" + MakeLog(kMinimal, 3, Pose);
  std::string crlf;
  for (char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  const auto log = ParseInputLog(crlf, "log.csv", {});
  EXPECT_EQ(log.rows, 3u);
  EXPECT_EQ(log.first_data_line, 4u);
  EXPECT_DOUBLE_EQ(log.accel_vertical_torso_mps2[2], 9.81);
}

TEST(ReplayInput, ReadsOptionalVelocitiesHeelStrikesAndDaemonColumns) {
  auto cols = kMinimal;
  cols.insert(cols.end(), {"hip_vel_l_rad_s", "hip_vel_r_rad_s", "heel_strike_l", "heel_strike_r",
                           "dt_s", "thigh_l_valid", "thigh_r_valid", "torso_valid", "estop",
                           "tau_cmd_l_Nm", "tau_cmd_r_Nm"});
  auto value = [](const std::string& c, int i) {
    if (c == "hip_vel_l_rad_s") return std::string("1.5");
    if (c == "hip_vel_r_rad_s") return std::string("-0.5");
    if (c == "heel_strike_l") return std::string(i == 2 ? "1" : "0");
    if (c == "dt_s") return std::string("0.004");
    if (c.find("valid") != std::string::npos) return std::string(i == 1 ? "0" : "1");
    if (c == "tau_cmd_l_Nm") return std::string("-3.25");
    return Pose(c, i);
  };
  const auto log = ParseInputLog(MakeLog(cols, 4, value), "log.csv", {});
  EXPECT_DOUBLE_EQ(log.hip_vel_rad_s[0][0], 1.5);
  EXPECT_DOUBLE_EQ(log.hip_vel_rad_s[1][3], -0.5);
  EXPECT_EQ(log.heel_strike[0][2], 1);
  EXPECT_EQ(log.heel_strike[0][1], 0);
  EXPECT_EQ(log.thigh_valid[0][1], 0);
  EXPECT_EQ(log.torso_valid[2], 1);
  EXPECT_DOUBLE_EQ(log.dt_s[0], 0.004);
  EXPECT_TRUE(log.has_recorded_torque());
  EXPECT_DOUBLE_EQ(log.recorded_tau_cmd_Nm[0][3], -3.25);
}

TEST(ReplayInput, MissingRequiredColumnIsNamed) {
  const std::vector<std::string> cols = {"time_s",
                                         "thigh_l_rad",
                                         "torso_rad",
                                         "accel_normal_l_mps2",
                                         "accel_normal_r_mps2",
                                         "accel_vertical_torso_mps2"};
  const auto e = ErrorOf(MakeLog(cols, 3, Pose));
  EXPECT_EQ(e.column(), "thigh_r_rad");
  EXPECT_EQ(e.line(), 1u);
  EXPECT_NE(std::string(e.what()).find("missing required column"), std::string::npos) << e.what();
}

TEST(ReplayInput, DetectorChannelsAreRequiredUnlessBothHeelStrikesAreGiven) {
  const std::vector<std::string> no_accel = {"time_s", "thigh_l_rad", "thigh_r_rad", "torso_rad",
                                             "heel_strike_l"};
  const auto e = ErrorOf(MakeLog(no_accel, 3, Pose));
  EXPECT_EQ(e.column(), "accel_normal_l_mps2");
  EXPECT_NE(std::string(e.what()).find("heel_strike_r"), std::string::npos) << e.what();

  auto both = no_accel;
  both.push_back("heel_strike_r");
  const auto log = ParseInputLog(MakeLog(both, 3, Pose), "log.csv", {});
  EXPECT_EQ(log.accel_normal_mps2[0].size(), 3u);  // filled with constants
  EXPECT_DOUBLE_EQ(log.accel_vertical_torso_mps2[0], 9.81);
}

TEST(ReplayInput, TimeMustBeTheFirstColumn) {
  std::vector<std::string> cols = kMinimal;
  std::swap(cols[0], cols[1]);
  const auto e = ErrorOf(MakeLog(cols, 3, Pose));
  EXPECT_EQ(e.column(), "thigh_l_rad");
  EXPECT_NE(std::string(e.what()).find("first column must be time_s"), std::string::npos);
}

TEST(ReplayInput, NonMonotonicTimeNamesTheRow) {
  std::string text = MakeLog(kMinimal, 6, Pose);
  test::SetField(text, 5, 0, "0.004");  // row 3 (file line 5) goes back in time
  const auto e = ErrorOf(text);
  EXPECT_EQ(e.line(), 5u);
  EXPECT_EQ(e.column(), "time_s");
  EXPECT_NE(std::string(e.what()).find("time does not increase"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("line 5"), std::string::npos) << e.what();
}

TEST(ReplayInput, VaryingRateNamesTheRow) {
  std::string text = MakeLog(kMinimal, 20, Pose);
  test::SetField(text, 12, 0, "0.0385");  // row 10: a step of 2.5 ms among 4 ms steps
  const auto e = ErrorOf(text);
  EXPECT_EQ(e.line(), 12u);
  EXPECT_EQ(e.column(), "time_s");
  EXPECT_NE(std::string(e.what()).find("varying rate"), std::string::npos) << e.what();
}

TEST(ReplayInput, SmallJitterWithinTheToleranceIsAccepted) {
  std::string text = MakeLog(kMinimal, 20, Pose);
  test::SetField(text, 12, 0, "0.0402");  // 5% off
  EXPECT_EQ(ParseInputLog(text, "log.csv", {}).rows, 20u);
  ReadOptions strict;
  strict.rate_tolerance = 0.01;
  EXPECT_EQ(ErrorOf(text, strict).line(), 12u);
}

TEST(ReplayInput, NonFiniteValueNamesRowAndColumn) {
  auto value = [](const std::string& c, int i) {
    return c == "torso_rad" && i == 4 ? std::string("nan") : Pose(c, i);
  };
  const auto e = ErrorOf(MakeLog(kMinimal, 8, value));
  EXPECT_EQ(e.line(), 6u);
  EXPECT_EQ(e.column(), "torso_rad");
  EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("--nan-as-fault"), std::string::npos) << e.what();
}

TEST(ReplayInput, NanAsFaultKeepsNonFiniteSensorValues) {
  auto value = [](const std::string& c, int i) {
    return c == "accel_normal_r_mps2" && i == 2 ? std::string("inf") : Pose(c, i);
  };
  ReadOptions o;
  o.nan_as_fault = true;
  const auto log = ParseInputLog(MakeLog(kMinimal, 4, value), "log.csv", o);
  EXPECT_TRUE(std::isinf(log.accel_normal_mps2[1][2]));
}

TEST(ReplayInput, NonFiniteTimeIsAnErrorEvenWithNanAsFault) {
  std::string text = MakeLog(kMinimal, 5, Pose);
  test::SetField(text, 4, 0, "nan");
  ReadOptions o;
  o.nan_as_fault = true;
  const auto e = ErrorOf(text, o);
  EXPECT_EQ(e.line(), 4u);
  EXPECT_EQ(e.column(), "time_s");
}

TEST(ReplayInput, AHeldSampleMayCarryANonFiniteValue) {
  auto cols = kMinimal;
  cols.push_back("thigh_l_valid");
  auto value = [](const std::string& c, int i) {
    if (c == "thigh_l_valid") return std::string(i == 2 ? "0" : "1");
    if (c == "thigh_l_rad" && i == 2) return std::string("nan");
    return Pose(c, i);
  };
  EXPECT_EQ(ParseInputLog(MakeLog(cols, 4, value), "log.csv", {}).rows, 4u);
}

TEST(ReplayInput, TextInANumberColumnNamesRowAndColumn) {
  auto value = [](const std::string& c, int i) {
    return c == "thigh_r_rad" && i == 1 ? std::string("0.1rad") : Pose(c, i);
  };
  const auto e = ErrorOf(MakeLog(kMinimal, 3, value));
  EXPECT_EQ(e.line(), 3u);
  EXPECT_EQ(e.column(), "thigh_r_rad");
  EXPECT_NE(std::string(e.what()).find("'0.1rad'"), std::string::npos) << e.what();
}

TEST(ReplayInput, HeelStrikeMustBeZeroOrOne) {
  auto cols = kMinimal;
  cols.push_back("heel_strike_r");
  auto value = [](const std::string& c, int i) {
    return c == "heel_strike_r" ? std::string(i == 2 ? "2" : "0") : Pose(c, i);
  };
  const auto e = ErrorOf(MakeLog(cols, 4, value));
  EXPECT_EQ(e.line(), 4u);
  EXPECT_EQ(e.column(), "heel_strike_r");
}

TEST(ReplayInput, WrongNumberOfFieldsNamesTheRow) {
  std::string text = MakeLog(kMinimal, 4, Pose);
  test::SetField(text, 3, 6, "9.81,1");  // line 3 gets an extra field
  EXPECT_EQ(ErrorOf(text).line(), 3u);
  std::string shorter = MakeLog(kMinimal, 4, Pose);
  test::SetField(shorter, 4, 5, "0\n0.02,1,2,3,4,5");  // line 4: 6 fields, line 5 too
  EXPECT_EQ(ErrorOf(shorter).line(), 4u);
}

TEST(ReplayInput, ADuplicateKnownColumnIsAnError) {
  auto cols = kMinimal;
  cols.push_back("torso_rad");
  const auto e = ErrorOf(MakeLog(cols, 3, Pose));
  EXPECT_EQ(e.column(), "torso_rad");
  EXPECT_NE(std::string(e.what()).find("twice"), std::string::npos);
}

TEST(ReplayInput, NeedsTwoRowsForARate) {
  const auto e = ErrorOf(MakeLog(kMinimal, 1, Pose));
  EXPECT_NE(std::string(e.what()).find("two data rows"), std::string::npos);
}

TEST(ReplayInput, BlankLinesOnlyAtTheEnd) {
  EXPECT_EQ(ParseInputLog(MakeLog(kMinimal, 3, Pose) + "\n\n", "log.csv", {}).rows, 3u);
  std::string text = MakeLog(kMinimal, 3, Pose);
  test::SetField(text, 3, 6, "9.81\n");  // an empty line 4 before line 5's data
  EXPECT_EQ(ErrorOf(text).line(), 4u);
}

TEST(ReplayInput, ReadsAFileAndNamesItInErrors) {
  test::TempDir dir;
  test::WriteText(dir.File("a.csv"), MakeLog(kMinimal, 3, Pose));
  EXPECT_EQ(ReadInputLog(dir.File("a.csv"), {}).rows, 3u);
  try {
    ReadInputLog(dir.File("missing.csv"), {});
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.csv"), std::string::npos);
  }
}

// loa_target / loa_rate_per_s: optional, together, and checked (never excused by
// --nan-as-fault: they are requests, not sensor values).
TEST(ReplayInput, LoaColumnsAreReadAndEachBadValueNamesLineAndColumn) {
  std::vector<std::string> cols = kMinimal;
  cols.insert(cols.end(), {"loa_rate_per_s", "loa_target"});
  auto with = [&](const std::string& target, const std::string& rate, int bad_row) {
    return MakeLog(cols, 6, [&](const std::string& c, int i) {
      if (c == "loa_target") return i == bad_row ? target : std::string("0.5");
      if (c == "loa_rate_per_s") return i == bad_row ? rate : std::string("0.1");
      return Pose(c, i);
    });
  };
  const auto log = ParseInputLog(with("0.25", "0.05", 3), "log.csv", {});
  ASSERT_TRUE(log.has_loa());
  EXPECT_EQ(log.loa_target[2], 0.5);
  EXPECT_EQ(log.loa_target[3], 0.25);
  EXPECT_EQ(log.loa_rate_per_s[3], 0.05);
  EXPECT_FALSE(ParseInputLog(MakeLog(kMinimal, 3, Pose), "log.csv", {}).has_loa());

  struct Case {
    std::string target, rate, column, what;
  };
  for (const Case& c : std::vector<Case>{
           {"1.5", "0.1", "loa_target", "level of assistance must be in [0, 1], got 1.5"},
           {"-0.1", "0.1", "loa_target", "level of assistance must be in [0, 1], got -0.1"},
           {"nan", "0.1", "loa_target", "non-finite value"},
           {"0.5", "0", "loa_rate_per_s", "ramp rate must be positive, got 0"},
           {"0.5", "-1", "loa_rate_per_s", "ramp rate must be positive, got -1"},
           {"0.5", "inf", "loa_rate_per_s", "non-finite value"}}) {
    ReadOptions o;
    o.nan_as_fault = true;
    const auto e = ErrorOf(with(c.target, c.rate, 4), o);
    EXPECT_EQ(e.line(), 6u) << c.target << " " << c.rate;  // header is line 1, row 4 line 6
    EXPECT_EQ(e.column(), c.column);
    EXPECT_EQ(std::string(e.what()), "log.csv line 6, column '" + c.column + "': " + c.what);
  }
  // One without the other is an error on the header line, naming the missing one.
  std::vector<std::string> half = kMinimal;
  half.push_back("loa_target");
  const auto e = ErrorOf(MakeLog(half, 3, [](const std::string& c, int i) {
    return c == "loa_target" ? std::string("0.5") : Pose(c, i);
  }));
  EXPECT_EQ(e.line(), 1u);
  EXPECT_EQ(e.column(), "loa_rate_per_s");
  EXPECT_NE(std::string(e.what()).find("come together"), std::string::npos) << e.what();
}

// The law's event columns (param_version and after): read when present, and each bad
// value an error naming the line and the column, --nan-as-fault or not.
TEST(ReplayInput, EventColumnsAreReadAndEachBadValueNamesLineAndColumn) {
  std::vector<std::string> cols = kMinimal;
  cols.insert(cols.end(), {"param_version", "mass_kg", "law_reset", "fault_clear", "fault_raised",
                           "ramp_frozen"});
  auto with = [&](const std::string& column, const std::string& bad, int bad_row) {
    return MakeLog(cols, 6, [&](const std::string& c, int i) {
      if (c == column && i == bad_row) return bad;
      if (c == "param_version") return std::string(i < 3 ? "1" : "2");
      if (c == "mass_kg") return std::string("72.5");
      if (c == "fault_raised") return std::string(i == 2 ? "41" : "0");
      if (c == "law_reset" || c == "fault_clear") return std::string(i == 4 ? "1" : "0");
      if (c == "ramp_frozen") return std::string(i >= 3 ? "1" : "0");
      return Pose(c, i);
    });
  };
  const auto log = ParseInputLog(with("", "", -1), "log.csv", {});
  ASSERT_TRUE(log.has_param_version());
  ASSERT_TRUE(log.has_mass());
  EXPECT_EQ(log.param_version[2], 1.0);
  EXPECT_EQ(log.param_version[3], 2.0);
  EXPECT_EQ(log.mass_kg[5], 72.5);
  EXPECT_EQ(log.fault_raised[2], 41.0);
  EXPECT_EQ(log.law_reset[4], 1);
  EXPECT_EQ(log.fault_clear[3], 0);
  EXPECT_EQ(log.ramp_frozen[3], 1);
  EXPECT_FALSE(ParseInputLog(MakeLog(kMinimal, 3, Pose), "log.csv", {}).has_param_version());

  struct Case {
    std::string column, value, what;
  };
  for (const Case& c : std::vector<Case>{
           {"param_version", "0", "a parameter version is an integer >= 1, got 0"},
           {"param_version", "2.5", "a parameter version is an integer >= 1, got 2.5"},
           {"param_version", "nan", "non-finite value"},
           {"param_version", "v2", "not a number: 'v2'"},
           {"mass_kg", "12", "body mass must be in (20, 250) kg, got 12"},
           {"mass_kg", "inf", "non-finite value"},
           {"fault_raised", "44",
            "a raised fault is 0 or the number of a latching fault (1-95 but 44, "
            "controller/fault.hpp), got 44"},
           {"fault_raised", "96",
            "a raised fault is 0 or the number of a latching fault (1-95 but 44, "
            "controller/fault.hpp), got 96"},
           {"fault_raised", "3.5",
            "a raised fault is 0 or the number of a latching fault (1-95 but 44, "
            "controller/fault.hpp), got 3.5"},
           {"law_reset", "2", "must be 0 or 1, got '2'"},
           {"fault_clear", "yes", "must be 0 or 1, got 'yes'"},
           {"ramp_frozen", "-1", "must be 0 or 1, got '-1'"}}) {
    ReadOptions o;
    o.nan_as_fault = true;
    const auto e = ErrorOf(with(c.column, c.value, 4), o);
    EXPECT_EQ(e.line(), 6u) << c.column << " " << c.value;
    EXPECT_EQ(e.column(), c.column);
    EXPECT_EQ(std::string(e.what()), "log.csv line 6, column '" + c.column + "': " + c.what);
  }
}

}  // namespace
}  // namespace exotune::replay
