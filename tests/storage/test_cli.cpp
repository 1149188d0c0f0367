// The exotune-db command line, run as a process: the commands of issue 6 with --db.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <exotune/storage/export.hpp>
#include <exotune/storage/session_writer.hpp>
#include <exotune/storage/store.hpp>
#include <nlohmann/json.hpp>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using testing::MakeSave;
using testing::MakeWalking;
using testing::ReadBytes;
using testing::TempDir;
using testing::WriteBytes;

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr
};

Result RunDb(const std::string& args) {
  const std::string cmd = std::string(EXOTUNE_DB_EXE) + " " + args + " 2>&1";
  Result r;
  std::FILE* p = ::popen(cmd.c_str(), "r");
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class CliTest : public ::testing::Test {
 protected:
  std::string Db() const { return "--db " + dir_.File("cli.db"); }
  TempDir dir_;
};

TEST_F(CliTest, AStudyFromTheCommandLine) {
  auto r = RunDb(Db() + " add-participant P01 --mass 72.5 --height 1.74");
  ASSERT_EQ(r.code, 0) << r.out;
  r = RunDb(Db() + " participants");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("P01"), std::string::npos);
  EXPECT_NE(r.out.find("72.5"), std::string::npos);

  // Two versions by import: the second changes two parameters.
  auto doc = nlohmann::json::parse(R"({"params": {"gait.k_ext.left": 1.2}})");
  WriteBytes(dir_.File("a.json"), doc.dump());
  doc["params"]["gait.k_ext.left"] = 1.5;
  doc["params"]["gait.theta_ext_eq.left"] = 0.1;
  WriteBytes(dir_.File("b.json"), doc.dump());
  r = RunDb(Db() + " import-profile P01 " + dir_.File("a.json") + " --author alice");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("saved version 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(std::to_string(controller::kParamCount - 1) +
                       " parameter(s) missing, the table defaults are used"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("has no schema_hash"), std::string::npos) << r.out;
  r = RunDb(Db() + " import-profile P01 " + dir_.File("b.json") +
            " --author bob --note 'too late on stairs'");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("saved version 2 (based on 1)"), std::string::npos) << r.out;

  r = RunDb(Db() + " profiles P01");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2 version(s), active 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("too late on stairs"), std::string::npos) << r.out;

  r = RunDb(Db() + " diff P01 1 2");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2 parameter(s) changed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gait.k_ext.left"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1.200 -> 1.500"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("deg"), std::string::npos) << r.out;  // angle shown in degrees

  r = RunDb(Db() + " export-profile P01 --version 1");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto exported = nlohmann::json::parse(r.out.substr(r.out.find('{')));
  EXPECT_DOUBLE_EQ(exported["params"]["gait.k_ext.left"].get<double>(), 1.2);
  EXPECT_EQ(exported["provenance"]["version"], 1);

  r = RunDb(Db() + " export-profile P01 -o " + dir_.File("active.json"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_DOUBLE_EQ(
      nlohmann::json::parse(ReadBytes(dir_.File("active.json")))["params"]["gait.k_ext.left"]
          .get<double>(),
      1.5);

  r = RunDb(Db() + " check");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("schema version:  2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("integrity:       ok"), std::string::npos) << r.out;
}

TEST_F(CliTest, ExportSessionWritesCsvFiles) {
  std::int64_t session = 0;
  {
    auto s = Store::Open(dir_.File("cli.db"));
    s.AddParticipant(testing::MakeParticipant("P01"));
    session = s.StartSession({"P01", SessionKind::kAcclimation, "exo-01", "t", {}, {}}).id;
    SessionWriter w(&s, session, 250.0);
    for (const auto& x : MakeWalking(1000)) w.Record(x);
    w.Log({1, LoaChange{0.3, 0.05, 0.3, 0.05, false, false}});
  }
  const auto r =
      RunDb(Db() + " export-session " + std::to_string(session) + " --csv " + dir_.File("csv"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("1 event(s), 1000 telemetry sample(s)"), std::string::npos) << r.out;
  const auto tele =
      ReadBytes(dir_.File("csv/session-" + std::to_string(session) + "-telemetry.csv"));
  EXPECT_EQ(std::count(tele.begin(), tele.end(), '\n'), 1001);
  const auto sessions = RunDb(Db() + " sessions P01");
  EXPECT_NE(sessions.out.find("1000"), std::string::npos) << sessions.out;
}

TEST_F(CliTest, ErrorsAreClearAndExitCodesDistinguishThem) {
  // A file that is not a database: refused, untouched, exit 3.
  WriteBytes(dir_.File("notes.txt"), "do not overwrite me\n");
  auto r = RunDb("--db " + dir_.File("notes.txt") + " check");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("not an SQLite database"), std::string::npos) << r.out;
  EXPECT_EQ(ReadBytes(dir_.File("notes.txt")), "do not overwrite me\n");
  // A missing database is not created by read commands.
  r = RunDb("--db " + dir_.File("missing.db") + " participants");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("does not exist"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir_.File("missing.db")));
  // Unknown participant.
  ASSERT_EQ(RunDb(Db() + " add-participant P01 --mass 70").code, 0);
  r = RunDb(Db() + " profiles P99");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("no participant with code 'P99'"), std::string::npos) << r.out;
  // A conflicting import (based on a version that is no longer the latest): exit 4.
  WriteBytes(dir_.File("p.json"), R"({"params": {}})");
  ASSERT_EQ(RunDb(Db() + " import-profile P01 " + dir_.File("p.json")).code, 0);
  ASSERT_EQ(RunDb(Db() + " import-profile P01 " + dir_.File("p.json")).code, 0);
  r = RunDb(Db() + " import-profile P01 " + dir_.File("p.json") + " --based-on 1");
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("version 2 was saved by"), std::string::npos) << r.out;
  // Out-of-range import.
  WriteBytes(dir_.File("bad.json"), R"({"params": {"output.torque_limit": 99}})");
  r = RunDb(Db() + " import-profile P01 " + dir_.File("bad.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("output.torque_limit"), std::string::npos) << r.out;
  // Usage errors: exit 2, whatever the parser's complaint.
  EXPECT_EQ(RunDb(Db()).code, 2);                              // no command
  EXPECT_EQ(RunDb(Db() + " frobnicate").code, 2);              // unknown command
  EXPECT_EQ(RunDb(Db() + " diff P01 1").code, 2);              // missing argument
  EXPECT_EQ(RunDb(Db() + " diff P01 one two").code, 2);        // not a number
  EXPECT_EQ(RunDb(Db() + " export-session 1 --csv").code, 2);  // option without its value
  EXPECT_EQ(RunDb("--help").code, 0);
}

}  // namespace
}  // namespace exotune::storage
