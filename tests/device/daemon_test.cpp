// The real exotune-controller daemon in --sim mode, as a process: its flags, the
// statistics file, SIGTERM (ramp, exit motor mode, exit 0), bad scenario files, and a
// log recorded with --record-inputs replayed by exotune-design bit for bit.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "subprocess.hpp"

namespace {

const std::string kExe = EXOTUNE_CONTROLLER_EXE;
const std::string kDesign = EXOTUNE_DESIGN_EXE;

std::string TempDir() {
  char tmpl[] = "/tmp/exotune-daemon-test.XXXXXX";
  const char* d = mkdtemp(tmpl);
  return d ? d : "/tmp";
}

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  nlohmann::json j;
  in >> j;
  return j;
}

TEST(Daemon, SimRunForADurationExitsZeroAndWritesStatistics) {
  const std::string dir = TempDir();
  const auto r = exotune::test::Run({kExe, "--sim", "--duration", "2", "--stats-json",
                                     dir + "/stats.json", "--start", "--loa", "0.2"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["rate_hz"], 250.0);
  EXPECT_GT(j["ticks"].get<int>(), 450);
  for (const char* k : {"p50", "p99", "max"}) {
    EXPECT_TRUE(j["jitter_us"].contains(k));
    EXPECT_TRUE(j["compute_us"].contains(k));
  }
  EXPECT_TRUE(j.contains("overruns"));
  EXPECT_EQ(j["final_state"], "stopped");
  EXPECT_EQ(j["fault"], 0);
  EXPECT_TRUE(j["motors_exited"].get<bool>());
  std::filesystem::remove_all(dir);
}

TEST(Daemon, SigtermRampsDownLeavesMotorModeAndExitsZero) {
  const std::string dir = TempDir();
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 2);
    execl(kExe.c_str(), kExe.c_str(), "--sim", "--start", "--loa", "0.3", "--stats-json",
          (dir + "/stats.json").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const auto t0 = std::chrono::steady_clock::now();
  kill(pid, SIGTERM);
  int st = 0;
  waitpid(pid, &st, 0);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0);
  EXPECT_LT(took, 2.0) << "ramp (0.5 s) and motor-mode exit are bounded";
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["final_state"], "stopped");
  EXPECT_TRUE(j["motors_exited"].get<bool>());
  std::filesystem::remove_all(dir);
}

TEST(Daemon, ScenarioErrorsNameTheLineAndExitTwo) {
  const std::string dir = TempDir();
  Write(dir + "/bad.txt", "stand 2\nwalk sideways 10\n");
  auto r = exotune::test::Run({kExe, "--sim", "--scenario", dir + "/bad.txt", "--duration", "1"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.txt:2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sideways"), std::string::npos) << r.err;
  Write(dir + "/bad2.txt", "stand 2\nat 1 imu_dropout elbow 0.5\n");
  r = exotune::test::Run({kExe, "--sim", "--scenario", dir + "/bad2.txt", "--duration", "1"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad2.txt:2"), std::string::npos) << r.err;
  r = exotune::test::Run({kExe, "--sim", "--scenario", dir + "/missing.txt"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("missing.txt"), std::string::npos) << r.err;
  std::filesystem::remove_all(dir);
}

TEST(Daemon, BadUsageExitsTwo) {
  EXPECT_EQ(exotune::test::Run({kExe, "--sim", "--can", "can0"}).status, 2);
  EXPECT_EQ(exotune::test::Run({kExe, "--can", "can0"}).status, 2);
  EXPECT_EQ(exotune::test::Run({kExe, "--sim", "--rate", "5000"}).status, 2);
  EXPECT_EQ(exotune::test::Run({kExe, "--sim", "--profile", "nope"}).status, 2);
}

TEST(Daemon, ScheduledFaultLatchesAndIsReported) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "stand 1\nwalk natural 10\nat 3 can_reply_loss right 0.5\n");
  const auto r =
      exotune::test::Run({kExe, "--sim", "--scenario", dir + "/sc.txt", "--start", "--loa", "0.3",
                          "--duration", "4", "--stats-json", dir + "/stats.json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["fault"], 41) << j.dump();
  EXPECT_EQ(j["first_cause"], 41);
  // The designed profile's output.torque_limit is 22 N·m; the AK80-9's torque field ±18.
  EXPECT_EQ(j["torque_limit_Nm"], 18.0);
  EXPECT_EQ(j["can_passive_events"], 0);
  std::filesystem::remove_all(dir);
}

// CAN error-passive from the simulated controller's error frames: a short episode is a
// warning on stderr and nothing else; one that lasts more than 1 s latches fault 9.
TEST(Daemon, ErrorPassiveIsWarnedAtOnceAndLatchedWhenItLasts) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "stand 1\nwalk natural 10\nat 2 can_passive 0.5\nat 3.5 can_passive 2\n");
  const auto r =
      exotune::test::Run({kExe, "--sim", "--scenario", dir + "/sc.txt", "--start", "--loa", "0.3",
                          "--duration", "5", "--stats-json", dir + "/stats.json"});
  ASSERT_EQ(r.status, 0) << r.err;
  std::size_t warnings = 0;
  for (std::size_t at = 0; (at = r.err.find("is error-passive", at)) != std::string::npos; ++at)
    ++warnings;
  EXPECT_EQ(warnings, 2u) << r.err;
  EXPECT_NE(r.err.find("the CAN controller is error-active again"), std::string::npos) << r.err;
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["fault"], 9) << j.dump();
  EXPECT_EQ(j["first_cause"], 9);
  EXPECT_EQ(j["can_passive_events"], 2);
  std::filesystem::remove_all(dir);
}

// The GX5 decimations come from the base rates the IMUs report (the simulated ones say
// 1 kHz): a loop rate that does not divide them is refused at start-up, naming both.
TEST(Daemon, LoopRateThatTheImuBaseRateCannotDeliverFailsTheStartup) {
  const auto r = exotune::test::Run({kExe, "--sim", "--rate", "300", "--duration", "1"});
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("left thigh IMU: start-up failed at 'get IMU base rate"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("1000 Hz, is not a whole multiple of the 300 Hz"), std::string::npos)
      << r.err;
  const auto ok = exotune::test::Run({kExe, "--sim", "--rate", "500", "--duration", "0.5"});
  EXPECT_EQ(ok.status, 0) << ok.err;
}

// Issue 8: a replay of a log the daemon recorded reproduces its commanded torques.
TEST(Daemon, RecordedInputsReplayBitForBit) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt",
        "seed 3\nstand 1\nwalk natural 4\nstairs up 3\nstand 1\nat 1.5 imu_dropout left 0.012\n");
  bool proved = false;
  // A stall early in a run leaves too short a prefix: try again (up to three runs).
  for (int attempt = 0; attempt < 3; ++attempt) {
    const auto r = exotune::test::Run({kExe, "--sim", "--scenario", dir + "/sc.txt", "--start",
                                       "--loa", "0.5", "--duration", "9", "--record-inputs",
                                       dir + "/log.csv", "--stats-json", dir + "/stats.json"});
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = ReadJson(dir + "/stats.json");
    const auto rows = j["rows_recorded"].get<std::size_t>();
    const auto replayable = j["replayable_rows"].get<std::size_t>();
    EXPECT_GT(rows, 2000u);
    // Normally only the shutdown ramp is not replayable; a loop stall (a loaded machine,
    // a sanitizer build) ends the replayable part early, and the prefix below copes.
    if (replayable <= rows - 200) {
      std::fprintf(stderr, "attempt %d: %zu of %zu rows replayable (a loop stall)\n", attempt,
                   replayable, rows);
    }
    // The replayable prefix: comments, header, rows. exotune-design replay refuses a log
    // whose time step varies by more than 100 % (--rate-tolerance <= 1); on a loaded
    // machine (or a VM losing its CPU) the loop may stall a tick or two, which the log
    // records faithfully. So the prefix ends before the first such step, and must still
    // hold at least 2 s of ticks.
    std::ifstream in(dir + "/log.csv");
    double prev_t = -1.0;
    std::ofstream out(dir + "/prefix.csv");
    std::string line;
    std::size_t data = 0;
    bool header = false;
    double max_tau = 0.0;
    int invalid_left = 0;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (line[0] == '#' || !header) {
        header = header || line[0] != '#';
        out << line << "\n";
        continue;
      }
      const double t = std::stod(line.substr(0, line.find(',')));
      if (prev_t >= 0.0 && t - prev_t > 0.0079) break;
      prev_t = t;
      if (data++ >= replayable) break;
      out << line << "\n";
      // tau_cmd_l_Nm is the 13th column, thigh_l_valid the 9th.
      std::stringstream ss(line);
      std::string f;
      for (int c = 0; std::getline(ss, f, ','); ++c) {
        if (c == 12) max_tau = std::max(max_tau, std::abs(std::stod(f)));
        if (c == 8 && f == "0") ++invalid_left;
      }
    }
    out.close();
    if (data < 500) {
      std::fprintf(stderr, "attempt %d: the loop stalled %zu ticks in\n", attempt, data);
      continue;
    }
    EXPECT_GT(max_tau, 2.0) << "the log has real assistance in it";
    EXPECT_GE(invalid_left, 2) << "the dropout is in the log";
    // The daemon ran the designed default profile (its default): replay that one.
    const auto rep = exotune::test::Run(
        {kDesign, "replay", "--params",
         std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json", "--input",
         dir + "/prefix.csv", "--out", dir + "/out.csv", "--loa", "0.5", "--mass", "70",
         // The loop's real jitter: steps up to 2 periods
         // (the law uses the recorded dt_s anyway).
         "--rate-tolerance", "1", "--check-recorded"});
    EXPECT_EQ(rep.status, 0) << rep.err;
    EXPECT_NE(rep.err.find("reproduced"), std::string::npos) << rep.err;
    proved = true;
    break;
  }
  if (!proved) GTEST_SKIP() << "three runs stalled within 2 s: no prefix to replay";
  std::filesystem::remove_all(dir);
}

// Issue 8: a level of assistance changed during the session (`loa X RATE` on --commands)
// is in the log (loa_target, loa_rate_per_s): it no longer ends the replayable part, and
// the replay reproduces tau_cmd bit for bit through the changes.
TEST(Daemon, RecordedInputsReplayBitForBitThroughLevelChanges) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "seed 5\nstand 1\nwalk natural 5\nstairs up 2\nstand 1\n");
  bool proved = false;
  for (int attempt = 0; attempt < 3 && !proved; ++attempt) {
    int in[2];
    ASSERT_EQ(pipe(in), 0);
    const pid_t pid = fork();
    if (pid == 0) {
      dup2(in[0], 0);
      close(in[0]);
      close(in[1]);
      const int out = open((dir + "/cmd.out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = open((dir + "/cmd.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, 1);
      dup2(err, 2);
      execl(kExe.c_str(), kExe.c_str(), "--sim", "--scenario", (dir + "/sc.txt").c_str(), "--start",
            "--loa", "0.5", "--duration", "9", "--commands", "--record-inputs",
            (dir + "/log.csv").c_str(), "--stats-json", (dir + "/stats.json").c_str(),
            // A stall (slow sanitizer builds, a loaded VM) must not latch the overrun
            // fault and refuse the second level change: stalls are handled below.
            "--overrun-fault-ms", "500", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(in[0]);
    // Down while still ramping up (at output.loa_rate_max, 0.1/s), then up more slowly.
    std::this_thread::sleep_for(std::chrono::milliseconds(3500));
    const std::string down = "loa 0.2 0.1\n", up = "loa 0.6 0.05\n";
    ASSERT_EQ(write(in[1], down.data(), down.size()), static_cast<ssize_t>(down.size()));
    std::this_thread::sleep_for(std::chrono::milliseconds(2000));
    ASSERT_EQ(write(in[1], up.data(), up.size()), static_cast<ssize_t>(up.size()));
    close(in[1]);
    int st = 0;
    waitpid(pid, &st, 0);
    ASSERT_TRUE(WIFEXITED(st));
    ASSERT_EQ(WEXITSTATUS(st), 0);
    std::ifstream cmd_out(dir + "/cmd.out");
    const std::string replies((std::istreambuf_iterator<char>(cmd_out)),
                              std::istreambuf_iterator<char>());
    std::size_t accepted = 0;
    for (std::size_t at = 0; (at = replies.find("loa: accepted", at)) != std::string::npos; ++at)
      ++accepted;
    ASSERT_EQ(accepted, 2u) << replies;

    const auto j = ReadJson(dir + "/stats.json");
    const auto rows = j["rows_recorded"].get<std::size_t>();
    const auto replayable = j["replayable_rows"].get<std::size_t>();
    EXPECT_GT(rows, 2000u);
    // The rows where loa_target changes, over the whole log; and, as above, the prefix a
    // replay reads: the replayable rows before the first loop stall.
    std::ifstream in_log(dir + "/log.csv");
    std::ofstream out(dir + "/prefix.csv");
    std::string line, prev_target;
    std::size_t row = 0, prefix = 0, col_target = 0;
    std::vector<std::size_t> changes;
    bool header = false, stalled = false;
    double prev_t = -1.0;
    while (std::getline(in_log, line)) {
      if (line.empty()) continue;
      if (line[0] == '#' || !header) {
        if (line[0] != '#') {
          header = true;
          std::stringstream hs(line);
          std::string name;
          for (std::size_t c = 0; std::getline(hs, name, ','); ++c) {
            if (name == "loa_target") col_target = c;
          }
        }
        out << line << "\n";
        continue;
      }
      std::stringstream ss(line);
      std::string f;
      for (std::size_t c = 0; std::getline(ss, f, ','); ++c) {
        if (c != col_target) continue;
        if (!prev_target.empty() && f != prev_target) changes.push_back(row);
        prev_target = f;
      }
      const double t = std::stod(line.substr(0, line.find(',')));
      stalled = stalled || (prev_t >= 0.0 && t - prev_t > 0.0079);
      prev_t = t;
      if (!stalled && row < replayable) {
        out << line << "\n";
        prefix = row + 1;
      }
      ++row;
    }
    out.close();
    ASSERT_GT(col_target, 0u) << "the log has a loa_target column";
    // The two commands, then the shutdown's request for 0 (where the replayable part ends).
    ASSERT_GE(changes.size(), 2u);
    if (j["fault"].get<int>() == 0) {
      EXPECT_GT(replayable, changes[1] + 250) << "the level changes do not end the replayable part";
    }
    if (prefix < changes[1] + 250) {
      std::fprintf(stderr,
                   "attempt %d: %zu of %zu rows replayable, changes at %zu and %zu, a loop "
                   "stall %zu rows in\n",
                   attempt, replayable, rows, changes[0], changes[1], prefix);
      continue;
    }
    const auto rep =
        exotune::test::Run({kDesign, "replay", "--params",
                            std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json",
                            "--input", dir + "/prefix.csv", "--out", dir + "/out.csv", "--loa",
                            "0.5", "--mass", "70", "--rate-tolerance", "1", "--check-recorded"});
    EXPECT_EQ(rep.status, 0) << rep.err;
    EXPECT_NE(rep.err.find("reproduced bit-for-bit"), std::string::npos) << rep.err;
    EXPECT_NE(rep.err.find("--loa is ignored"), std::string::npos) << rep.err;
    proved = true;
  }
  if (!proved) GTEST_SKIP() << "three runs stalled before the level changes: nothing to replay";
  std::filesystem::remove_all(dir);
}

}  // namespace
