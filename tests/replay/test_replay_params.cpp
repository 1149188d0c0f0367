// The recorded parameter sets (the sidecar LOG.params.jsonl): written by the daemon's
// writer, read back exactly, resolved against a log's param_version column; every bad
// line an error naming the file and the line, a missing version the log's line.
#include <gtest/gtest.h>

#include <exotune/controller/params.hpp>
#include <string>

#include "replay_input.hpp"
#include "replay_log.hpp"
#include "replay_params.hpp"
#include "replay_test_util.hpp"

namespace exotune::replay {
namespace {

namespace ctl = exotune::controller;
using ctl::ParamId;

std::string Line(std::uint64_t version, double t_s, double crossfade_s, const ctl::ParamSet& p) {
  char buf[kMaxParamRecordChars];
  return std::string(buf, FormatParamRecord(version, t_s, crossfade_s, p, buf, sizeof buf));
}

// s with n characters at pos replaced (by concatenation: GCC 12 warns falsely on
// std::string::replace here).
std::string Spliced(const std::string& s, std::size_t pos, std::size_t n, const std::string& with) {
  return s.substr(0, pos) + with + s.substr(pos + n);
}

// The InputError of parsing `text`, or a failure if it parses.
InputError ErrorOf(const std::string& text) {
  try {
    ParseRecordedParams(text, "log.csv.params.jsonl");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "parsed without error";
  return InputError("", 0, "");
}

TEST(RecordedParams, TheWritersLinesReadBackToTheSameSets) {
  ctl::ParamSet a = ctl::ParamSet::Defaults(), b = a;
  b[ParamId::kGaitKExtLeft] = 0.1 + 0.2;  // not a short decimal: must survive exactly
  b[ParamId::kOutTorqueCutoff] = 3.0;
  const std::string text = Line(1, -1.0, 0.0, a) + "\n" + Line(7, 12.344, 0.5, b);
  const auto r = ParseRecordedParams(text, "x.jsonl");
  ASSERT_EQ(r.sets.size(), 2u);
  EXPECT_EQ(r.sets[0].version, 1u);
  EXPECT_LT(r.sets[0].t_s, 0.0) << "t_s absent";
  EXPECT_EQ(r.sets[0].crossfade_s, 0.0);
  EXPECT_EQ(r.sets[0].params.values, a.values);
  EXPECT_EQ(r.sets[1].version, 7u);
  EXPECT_EQ(r.sets[1].line, 3u) << "the blank line counts";
  EXPECT_EQ(r.sets[1].t_s, 12.344);
  EXPECT_EQ(r.sets[1].crossfade_s, 0.5);
  EXPECT_EQ(r.sets[1].params.values, b.values);
  EXPECT_EQ(r.Find(7), &r.sets[1]);
  EXPECT_EQ(r.Find(2), nullptr);
}

TEST(RecordedParams, EachBadLineNamesTheFileAndTheLine) {
  const ctl::ParamSet d = ctl::ParamSet::Defaults();
  const std::string good = Line(1, -1.0, 0.0, d);
  const std::string two = Line(2, 1.0, 0.5, d);
  const std::string key = "\"gait.k_ext.left\":";
  const auto at = two.find(key) + key.size();
  const auto value_len = two.find(',', at) - at;
  const std::string out_of_bounds = Spliced(two, at, value_len, "9");
  const std::string lacking = Spliced(two, two.find(key), key.size() + value_len + 1, "");
  const std::string other_hash =
      Spliced(two, two.find("\"schema_hash\":\"") + 15, 16, "0123456789abcdef");
  struct Case {
    std::string second_line, what;
  };
  for (const Case& c : std::vector<Case>{
           {"{\"version\": 2, \"params\": ", "not a JSON object: "},
           {"[1, 2]", "not a JSON object"},
           {"{\"params\": {}}", "\"version\" must be an integer >= 1, got nothing"},
           {"{\"version\": 0}", "\"version\" must be an integer >= 1, got 0"},
           {"{\"version\": \"2\"}", "\"version\" must be an integer >= 1, got \"2\""},
           {good, "version 1 again (first on line 1)"},
           {out_of_bounds, "version 2: 'gait.k_ext.left' = 9 N·m/kg/rad is above maximum"},
           {lacking, "version 2 lacks 1 parameter(s) (first: 'gait.k_ext.left')"},
           {other_hash, "version 2: schema_hash \"0123456789abcdef\" does not match"},
           {"{\"version\": 2, \"crossfade_s\": -0.5}", "\"crossfade_s\" must be a number >= 0"},
           {"{\"version\": 2, \"t_s\": \"soon\"}", "\"t_s\" must be a number >= 0"}}) {
    const auto e = ErrorOf(good + c.second_line + "\n");
    EXPECT_EQ(e.line(), 2u) << c.second_line;
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("log.csv.params.jsonl line 2: ", 0), 0u) << msg;
    EXPECT_NE(msg.find(c.what), std::string::npos) << msg << "\n  wanted: " << c.what;
  }
  EXPECT_NE(std::string(ErrorOf("\n\n").what()).find("no parameter set in the file"),
            std::string::npos);
}

// The log's param_version column against the sets: the changes where it changes, and a
// version the sidecar lacks an error on the log's line and column.
TEST(RecordedParams, AVersionTheSidecarLacksNamesTheLogsLineAndColumn) {
  const ctl::ParamSet d = ctl::ParamSet::Defaults();
  const auto sets =
      ParseRecordedParams(Line(1, -1.0, 0.0, d) + Line(2, 0.02, 0.5, d) + Line(3, 0.03, 0.0, d),
                          "log.csv.params.jsonl");
  const std::vector<std::string> cols = {"time_s",
                                         "thigh_l_rad",
                                         "thigh_r_rad",
                                         "torso_rad",
                                         "accel_normal_l_mps2",
                                         "accel_normal_r_mps2",
                                         "accel_vertical_torso_mps2",
                                         "param_version"};
  auto log_with = [&](std::vector<int> versions) {
    return ParseInputLog(
        test::MakeLog(cols, static_cast<int>(versions.size()),
                      [&](const std::string& c, int i) {
                        if (c == "param_version") return std::to_string(versions[std::size_t(i)]);
                        return std::string(c == "accel_vertical_torso_mps2" ? "9.81" : "0");
                      }),
        "log.csv", {});
  };
  const auto log = log_with({2, 2, 3, 3, 1});
  const auto s = ResolveParamSchedule(log, sets);
  EXPECT_EQ(s.initial->version, 2u);
  ASSERT_EQ(s.changes.size(), 2u);
  EXPECT_EQ(s.changes[0].row, 2u);
  EXPECT_EQ(s.changes[0].crossfade_s, 0.0);  // version 3's
  EXPECT_EQ(s.changes[1].row, 4u);
  EXPECT_EQ(ParamVersionChanges(log), (std::vector<std::size_t>{2, 4}));

  try {
    ResolveParamSchedule(log_with({1, 1, 5, 5}), sets);
    ADD_FAILURE() << "version 5 resolved";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4u);  // header line 1, row 2
    EXPECT_EQ(e.column(), "param_version");
    EXPECT_EQ(std::string(e.what()),
              "log.csv line 4, column 'param_version': version 5 is not in log.csv.params.jsonl");
  }
}

}  // namespace
}  // namespace exotune::replay
