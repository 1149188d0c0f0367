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
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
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
  // A loop stall on a loaded machine must not latch the overrun fault (its own tests).
  const auto r =
      exotune::test::Run({kExe, "--sim", "--duration", "2", "--stats-json", dir + "/stats.json",
                          "--start", "--loa", "0.2", "--overrun-fault-ms", "500"});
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
  ASSERT_EQ(j["imus"].size(), 3u) << j.dump();
  for (const auto& imu : j["imus"]) {
    EXPECT_GT(imu["samples"].get<int>(), 450) << imu.dump();
    EXPECT_EQ(imu["rejected"], 0) << imu.dump();
    EXPECT_EQ(imu["out_of_order"], 0) << imu.dump();
    EXPECT_EQ(imu["mismatched"], 0) << imu.dump();
  }
  std::filesystem::remove_all(dir);
}

// SIGINT and SIGTERM end the same way: the stop ramp, motor mode exited, exit 0.
void SignalRampsDownLeavesMotorModeAndExitsZero(int sig) {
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
  kill(pid, sig);
  int st = 0;
  waitpid(pid, &st, 0);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0) << strsignal(sig);
  // The ramp is 0.5 s; the rest (motor-mode exit, threads joined, the statistics written,
  // a sanitizer's leak scan) is bounded but slow on a loaded machine.
  EXPECT_LT(took, 5.0) << "ramp (0.5 s) and motor-mode exit are bounded";
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["final_state"], "stopped");
  EXPECT_TRUE(j["motors_exited"].get<bool>());
  std::filesystem::remove_all(dir);
}

TEST(Daemon, SigtermRampsDownLeavesMotorModeAndExitsZero) {
  SignalRampsDownLeavesMotorModeAndExitsZero(SIGTERM);
}

TEST(Daemon, SigintRampsDownLeavesMotorModeAndExitsZero) {
  SignalRampsDownLeavesMotorModeAndExitsZero(SIGINT);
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

TEST(Daemon, NegativeOrNonFiniteDurationIsRefusedWithStatusTwo) {
  for (const char* d : {"-1", "-0.5", "nan", "inf"}) {
    const auto r = exotune::test::Run({kExe, "--sim", "--duration", d});
    EXPECT_EQ(r.status, 2) << d << ": " << r.err;
    EXPECT_NE(r.err.find("--duration"), std::string::npos) << r.err;
  }
}

// The firmware profile from a file is the one the daemon uses: its torque range (15 N·m
// here) bounds the effective limit below the designed 22 N·m (and the built-in 18).
TEST(Daemon, FirmwareProfileFileIsUsedAndABadOneExitsTwoNamingTheField) {
  const std::string dir = TempDir();
  const std::string good =
      R"({"name": "ak80-9-bench", "position_rad": [-12.5, 12.5], "velocity_rad_s": [-25.64, 25.64],
          "torque_Nm": [-15, 15], "kp": [0, 500], "kd": [0, 5], "scaling": "katz",
          "temperature_offset_C": -40, "reply_lengths": [8], "reply_id": 0,
          "error_codes": "man1015"})";
  Write(dir + "/good.json", good);
  auto r = exotune::test::Run({kExe, "--sim", "--duration", "2", "--start", "--loa", "0.3",
                               "--firmware-profile", dir + "/good.json", "--stats-json",
                               dir + "/stats.json", "--overrun-fault-ms", "500"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["fault"], 0) << j.dump();
  EXPECT_EQ(j["torque_limit_Nm"], 15.0);
  std::string bad = good;
  bad.replace(bad.find("\"reply_id\": 0"), 13, "\"reply_id\": 9000");
  Write(dir + "/bad.json", bad);
  r = exotune::test::Run(
      {kExe, "--sim", "--duration", "1", "--firmware-profile", dir + "/bad.json"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(dir + "/bad.json: reply_id: "), std::string::npos) << r.err;
  r = exotune::test::Run({kExe, "--sim", "--duration", "1", "--profile", "ak80-9",
                          "--firmware-profile", dir + "/good.json"});
  EXPECT_EQ(r.status, 2) << "one or the other";
  std::filesystem::remove_all(dir);
}

TEST(Daemon, ScheduledFaultLatchesAndIsReported) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "stand 1\nwalk natural 10\nat 3 can_reply_loss right 0.5\n");
  const auto r =
      exotune::test::Run({kExe, "--sim", "--scenario", dir + "/sc.txt", "--start", "--loa", "0.3",
                          "--duration", "4", "--stats-json", dir + "/stats.json",
                          // A stall must not latch the overrun fault first.
                          "--overrun-fault-ms", "500"});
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
                          "--duration", "5", "--stats-json", dir + "/stats.json",
                          // A stall must not latch the overrun fault first.
                          "--overrun-fault-ms", "500"});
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
  // One run: the whole log replays, loop stalls included (--rate-tolerance 1000 below).
  {
    const auto r = exotune::test::Run({kExe, "--sim", "--scenario", dir + "/sc.txt", "--start",
                                       "--loa", "0.5", "--duration", "9", "--record-inputs",
                                       dir + "/log.csv", "--stats-json", dir + "/stats.json",
                                       // A stall must not end the assistance with a fault.
                                       "--overrun-fault-ms", "500"});
    ASSERT_EQ(r.status, 0) << r.err;
    const auto j = ReadJson(dir + "/stats.json");
    const auto rows = j["rows_recorded"].get<std::size_t>();
    const auto replayable = j["replayable_rows"].get<std::size_t>();
    EXPECT_GT(rows, 2000u);
    // Every row is replayable (the shutdown too) unless a row could not be queued.
    EXPECT_EQ(replayable, rows);
    // The replayable rows: comments, header, rows. On a loaded machine (or a VM losing its
    // CPU) the loop may stall, which the log records faithfully with its time step; the
    // law uses the recorded dt_s, and --rate-tolerance 1000 lets the replay take them.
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
      EXPECT_GT(t, prev_t) << "row " << data;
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
    ASSERT_GT(data, 2000u) << "rows replayable";
    EXPECT_GT(max_tau, 2.0) << "the log has real assistance in it";
    EXPECT_GE(invalid_left, 2) << "the dropout is in the log";
    // The daemon ran the designed default profile (its default): replay that one.
    const auto rep = exotune::test::Run(
        {kDesign, "replay", "--params",
         std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json", "--input",
         dir + "/prefix.csv", "--out", dir + "/out.csv", "--loa", "0.5", "--mass", "70",
         // The loop's real jitter and stalls (the law uses the recorded dt_s).
         "--rate-tolerance", "1000", "--check-recorded"});
    EXPECT_EQ(rep.status, 0) << rep.err;
    EXPECT_NE(rep.err.find("reproduced"), std::string::npos) << rep.err;
  }
  std::filesystem::remove_all(dir);
}

std::string ReadAll(const std::string& path);

// Runs the daemon with ARGS and writes SCRIPT's commands (after each one's delay) to its
// stdin in turn; returns its exit status (-1 if it did not exit normally). Its stdout
// (the replies) goes to DIR/cmd.out.
//
// Sequenced on the daemon's answers, not on sleeps alone: after a command that replies
// (`start: accepted ...`) the next waits for that reply, and a step "wait TEXT" sends
// `status` every 50 ms until a status line contains TEXT (e.g. "wait state=ready" after a
// stop: its ramp takes 0.5 s after the reply). An `error: ` line answers a command too.
// Each wait gives up after 10 s, and the test's own assertions then say what did not
// happen.
int RunWithCommands(const std::string& dir, const std::vector<std::string>& args,
                    const std::vector<std::pair<int, std::string>>& script) {
  int in[2];
  if (pipe(in) != 0) return -1;
  const std::string out_path = dir + "/cmd.out";
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(in[0], 0);
    close(in[0]);
    close(in[1]);
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = open((dir + "/cmd.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, 1);
    dup2(err, 2);
    std::vector<char*> argv = {const_cast<char*>(kExe.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(kExe.c_str(), argv.data());
    _exit(127);
  }
  close(in[0]);
  auto send = [&](const std::string& cmd) {
    const std::string line = cmd + "\n";
    return write(in[1], line.data(), line.size()) == static_cast<ssize_t>(line.size());
  };
  // Waits until the output after `from` has a line containing `what`; polls `status`
  // meanwhile when asked to. Returns false after 10 s.
  // A daemon that exited makes a write fail (EPIPE), not kill the test.
  signal(SIGPIPE, SIG_IGN);
  auto await = [&](std::size_t from, const std::string& what, bool poll_status) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < until) {
      if (poll_status && !send("status")) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      const std::string out = ReadAll(out_path);
      if (out.size() <= from) continue;
      // The command's reply, or the error line of one the daemon could not parse.
      if (out.find(what, from) != std::string::npos ||
          out.find("error: ", from) != std::string::npos)
        return true;
    }
    return false;
  };
  for (const auto& [delay_ms, cmd] : script) {
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const std::size_t from = ReadAll(out_path).size();
    if (cmd.rfind("wait ", 0) == 0) {
      await(from, cmd.substr(5), true);
      continue;
    }
    if (!send(cmd)) break;
    const std::string word = cmd.substr(0, cmd.find(' '));
    if (word != "status" && word != "quit") await(from, word + ": ", false);
  }
  close(in[1]);
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string ReadAll(const std::string& path) {
  std::ifstream f(path);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

std::size_t Count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = 0; (at = text.find(what, at)) != std::string::npos; ++at) ++n;
  return n;
}

// Issue 8: a level of assistance changed during the session (`loa X RATE` on --commands)
// is in the log (loa_target, loa_rate_per_s): it no longer ends the replayable part, and
// the replay reproduces tau_cmd bit for bit through the changes.
TEST(Daemon, RecordedInputsReplayBitForBitThroughLevelChanges) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "seed 5\nstand 1\nwalk natural 5\nstairs up 2\nstand 1\n");
  {
    // Down while still ramping up (at output.loa_rate_max, 0.1/s), then up more slowly.
    // --overrun-fault-ms 500: a stall (a sanitizer build, a loaded VM) must not latch the
    // overrun fault and refuse the second level change.
    ASSERT_EQ(RunWithCommands(dir,
                              {"--sim", "--scenario", dir + "/sc.txt", "--start", "--loa", "0.5",
                               "--duration", "9", "--commands", "--record-inputs", dir + "/log.csv",
                               "--stats-json", dir + "/stats.json", "--overrun-fault-ms", "500"},
                              {{3500, "loa 0.2 0.1"}, {2000, "loa 0.6 0.05"}}),
              0)
        << ReadAll(dir + "/cmd.err");
    const std::string replies = ReadAll(dir + "/cmd.out");
    ASSERT_EQ(Count(replies, "loa: accepted"), 2u) << replies;

    const auto j = ReadJson(dir + "/stats.json");
    const auto rows = j["rows_recorded"].get<std::size_t>();
    const auto replayable = j["replayable_rows"].get<std::size_t>();
    EXPECT_GT(rows, 2000u);
    // The rows where loa_target changes, over the whole log; and, as above, the rows a
    // replay reads: every replayable row, loop stalls included.
    std::ifstream in_log(dir + "/log.csv");
    std::ofstream out(dir + "/prefix.csv");
    std::string line, prev_target;
    std::size_t row = 0, prefix = 0, col_target = 0;
    std::vector<std::size_t> changes;
    bool header = false;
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
      EXPECT_GT(t, prev_t) << "row " << row;
      prev_t = t;
      if (row < replayable) {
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
    ASSERT_GE(prefix, changes[1] + 250) << "rows replayable past the second change";
    const auto rep =
        exotune::test::Run({kDesign, "replay", "--params",
                            std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json",
                            "--input", dir + "/prefix.csv", "--out", dir + "/out.csv", "--loa",
                            "0.5", "--mass", "70", "--rate-tolerance", "1000", "--check-recorded"});
    EXPECT_EQ(rep.status, 0) << rep.err;
    EXPECT_NE(rep.err.find("reproduced bit-for-bit"), std::string::npos) << rep.err;
    EXPECT_NE(rep.err.find("--loa is ignored"), std::string::npos) << rep.err;
  }
  std::filesystem::remove_all(dir);
}

// A recorded log as text columns: the header's names and every data row's fields.
struct LogTable {
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> preamble;  // the comment lines and the header, as written
  std::size_t Col(const std::string& n) const {
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (names[c] == n) return c;
    }
    return names.size();
  }
};

LogTable ReadLogTable(const std::string& path) {
  LogTable t;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#' || t.names.empty()) {
      t.preamble.push_back(line);
      if (line[0] != '#') {
        std::stringstream hs(line);
        for (std::string n; std::getline(hs, n, ',');) t.names.push_back(n);
      }
      continue;
    }
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string v; std::getline(ss, v, ',');) f.push_back(v);
    t.rows.push_back(std::move(f));
  }
  return t;
}

// The replay of a whole daemon log. Its time steps are the loop's, stalls included (a
// loaded machine, a sanitizer build, a VM losing its CPU): a large --rate-tolerance lets
// the replay read them, and the law uses the recorded dt_s anyway. No --params, --mass or
// --loa: the recording has them (the sets in LOG.params.jsonl beside it).
exotune::test::RunResult ReplayWholeLog(const std::string& dir,
                                        std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {
      kDesign,          "replay",           "--input", dir + "/log.csv",  "--out",
      dir + "/out.csv", "--rate-tolerance", "1000",    "--check-recorded"};
  args.insert(args.end(), extra.begin(), extra.end());
  return exotune::test::Run(args);
}

// Issue 8: a session with everything a console does to the law — a live parameter set
// applied while assisting (cross-faded), a Stop (its ramp, then the law's Reset), a
// non-live set applied while ready (at once), Start, an e-stop, its clear, Start again,
// and the shutdown at the end — is replayed from the recording alone (the sets from its
// sidecar, mass and level from its columns) with every commanded torque bit for bit.
TEST(Daemon, RecordedInputsReplayBitForBitThroughParameterChangesStopsAndClears) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "seed 9\nstand 1\nwalk natural 12\n");
  const std::string def = std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json";
  auto doc = ReadJson(def);
  auto& p = doc["params"];
  p["gait.k_ext.left"] = p["gait.k_ext.left"].get<double>() * 1.6;  // live
  p["gait.k_ext.right"] = p["gait.k_ext.right"].get<double>() * 1.6;
  p["gait.k_flex.left"] = p["gait.k_flex.left"].get<double>() * 0.5;
  Write(dir + "/live.json", doc.dump(2));
  p["output.torque_cutoff"] = 3.0;  // not live: only while not assisting
  Write(dir + "/cutoff.json", doc.dump(2));

  const int rc =
      RunWithCommands(dir,
                      {"--sim", "--scenario", dir + "/sc.txt", "--start", "--loa", "0.5",
                       "--duration", "9", "--commands", "--record-inputs", dir + "/log.csv",
                       "--stats-json", dir + "/stats.json", "--mass", "77",
                       // A loop stall must not latch the overrun fault and refuse the commands.
                       "--overrun-fault-ms", "500"},
                      // Live while walking: 1.5 s after the start-up is over (a slow
                      // start-up must not make it land before).
                      {{0, "wait state=assisting"},
                       {1500, "params " + dir + "/live.json"},
                       {1000, "stop"},
                       {0, "wait state=ready"},  // the stop's ramp is over
                       {0, "params " + dir + "/cutoff.json"},
                       {500, "start"},
                       {1000, "estop"},
                       {500, "clear"},
                       {0, "wait state=ready"},
                       {300, "start"}});
  ASSERT_EQ(rc, 0) << ReadAll(dir + "/cmd.err");
  const std::string replies = ReadAll(dir + "/cmd.out");
  ASSERT_EQ(Count(replies, "params: accepted"), 2u) << replies;
  ASSERT_NE(replies.find("applied with a 0.5 s cross-fade"), std::string::npos) << replies;
  ASSERT_EQ(Count(replies, "start: accepted (reason 0: assisting)"), 2u) << replies;
  ASSERT_NE(replies.find("clear: accepted"), std::string::npos) << replies;

  const auto j = ReadJson(dir + "/stats.json");
  const auto recorded = j["rows_recorded"].get<std::size_t>();
  EXPECT_EQ(j["replayable_rows"].get<std::size_t>(), recorded)
      << "no command ends the replayable part any more";
  const LogTable t = ReadLogTable(dir + "/log.csv");
  ASSERT_EQ(t.rows.size(), recorded);
  const std::size_t c_version = t.Col("param_version"), c_reset = t.Col("law_reset"),
                    c_clear = t.Col("fault_clear"), c_estop = t.Col("estop"),
                    c_mass = t.Col("mass_kg"), c_tau = t.Col("tau_cmd_l_Nm");
  ASSERT_LT(c_mass, t.names.size());
  std::vector<std::size_t> version_changes, resets, clears, estops;
  double max_tau = 0.0;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& r = t.rows[i];
    ASSERT_EQ(r.size(), t.names.size()) << "row " << i;
    EXPECT_EQ(r[c_mass], "77");
    if (i > 0 && r[c_version] != t.rows[i - 1][c_version]) version_changes.push_back(i);
    if (r[c_reset] == "1") resets.push_back(i);
    if (r[c_clear] == "1") clears.push_back(i);
    if (r[c_estop] == "1") estops.push_back(i);
    max_tau = std::max(max_tau, std::abs(std::stod(r[c_tau])));
  }
  ASSERT_EQ(version_changes.size(), 2u);
  ASSERT_EQ(resets.size(), 1u) << "the Stop's ramp ends with the law's Reset";
  ASSERT_EQ(clears.size(), 1u);
  ASSERT_EQ(estops.size(), 1u);
  EXPECT_LT(version_changes[0], resets[0]);
  EXPECT_LT(resets[0], version_changes[1]);
  EXPECT_LT(estops[0], clears[0]);
  EXPECT_GT(max_tau, 2.0) << "the log has real assistance in it";

  // The whole log, the shutdown included, from the recording alone.
  const auto rep = ReplayWholeLog(dir);
  EXPECT_EQ(rep.status, 0) << rep.err;
  EXPECT_NE(rep.err.find("reproduced bit-for-bit"), std::string::npos) << rep.err;
  EXPECT_NE(rep.err.find("the recording's version 1, then 2 recorded change(s)"), std::string::npos)
      << rep.err;
  // The designed profile throughout instead (the changes not applied): the torque
  // differs from the first change on, so the test above could fail. Not always on the
  // change's own line (4: two comments and the header): the fade's first ticks barely
  // move the gains, and a tick whose torque does not depend on them (held by the slew
  // limit, or the spring at its zero) is the same under both sets. So the first
  // difference is within the 0.5 s fade (125 rows) after the change, never before it.
  const auto other = ReplayWholeLog(dir, {"--params", def});
  EXPECT_EQ(other.status, 1) << other.err;
  EXPECT_NE(other.err.find("records 2 parameter change(s)"), std::string::npos) << other.err;
  const std::string differ = "differ from the replay from line ";
  const auto at = other.err.find(differ);
  ASSERT_NE(at, std::string::npos) << other.err;
  const std::size_t first_line = std::stoul(other.err.substr(at + differ.size()));
  EXPECT_GE(first_line, version_changes[0] + 4) << other.err;
  EXPECT_LT(first_line, version_changes[0] + 4 + 125) << other.err;
  std::filesystem::remove_all(dir);
}

// A level request the law clamps itself: `loa 0.3 0.1` kept for Start (0.1 /s, the
// maximum of the set in use), then a set with output.loa_rate_max 0.05 applied at once
// while ready, then Start: the law ramps at 0.05 /s and reports limit 98 (kLimitLoaRate)
// while it does; later a faster set (0.2 /s) fades in while assisting and `loa 0.5 0.2`
// comes during the fade. The log records the rate as asked and the law's limit code on
// every tick; the replay's limit column equals it row by row, as its torques do.
TEST(Daemon, RecordedInputsReplayTheLimitCodeOfALevelRequestTheLawClamped) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "seed 3\nstand 1\nwalk natural 12\n");
  const std::string def = std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json";
  auto doc = ReadJson(def);
  doc["params"]["output.loa_rate_max"] = 0.05;
  Write(dir + "/slow.json", doc.dump(2));
  doc["params"]["output.loa_rate_max"] = 0.2;
  Write(dir + "/fast.json", doc.dump(2));

  const int rc = RunWithCommands(
      dir,
      {"--sim", "--scenario", dir + "/sc.txt", "--duration", "9", "--commands", "--record-inputs",
       dir + "/log.csv", "--stats-json", dir + "/stats.json", "--overrun-fault-ms", "500"},
      {{0, "wait state=ready"},  // the start-up is over
       {500, "loa 0.3 0.1"},
       {300, "params " + dir + "/slow.json"},
       {1200, "start"},
       {3000, "params " + dir + "/fast.json"},
       {200, "loa 0.5 0.2"}});
  ASSERT_EQ(rc, 0) << ReadAll(dir + "/cmd.err");
  const std::string replies = ReadAll(dir + "/cmd.out");
  ASSERT_EQ(Count(replies, "params: accepted"), 2u) << replies;
  ASSERT_EQ(Count(replies, "start: accepted (reason 0: assisting)"), 1u) << replies;

  const LogTable t = ReadLogTable(dir + "/log.csv");
  const std::size_t c_limit = t.Col("limit"), c_rate = t.Col("loa_rate_per_s");
  ASSERT_LT(c_limit, t.names.size()) << "the log has the law's limit code";
  ASSERT_LT(c_rate, t.names.size());
  std::size_t clamped = 0;
  bool asked = false;
  for (const auto& r : t.rows) {
    ASSERT_EQ(r.size(), t.names.size());
    clamped += r[c_limit] == "98";
    asked = asked || r[c_rate] == "0.1";  // the Start's rate as asked, above the law's 0.05
  }
  EXPECT_GT(clamped, 250u) << "the law clamped the Start's rate for seconds";
  EXPECT_TRUE(asked);

  const auto rep = ReplayWholeLog(dir);
  EXPECT_EQ(rep.status, 0) << rep.err;
  EXPECT_NE(rep.err.find("tau_cmd_*_Nm are reproduced bit-for-bit"), std::string::npos) << rep.err;
  EXPECT_NE(rep.err.find("the recorded limit codes are reproduced"), std::string::npos) << rep.err;
  // The output's limit column, row by row.
  const LogTable out = ReadLogTable(dir + "/out.csv");
  const std::size_t o_limit = out.Col("limit");
  ASSERT_LT(o_limit, out.names.size());
  ASSERT_EQ(out.rows.size(), t.rows.size());
  std::size_t same98 = 0;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    ASSERT_EQ(out.rows[i][o_limit], t.rows[i][c_limit]) << "row " << i;
    same98 += out.rows[i][o_limit] == "98";
  }
  EXPECT_EQ(same98, clamped);
  std::filesystem::remove_all(dir);
}

// Issue 8: a device fault (the right motor's replies lost: fault 41, raised into the law
// by the runtime's supervision, the motors out of motor mode) and its clear (re-activation,
// then Start) are in the log, so the replay follows the fault ramp and the restart.
TEST(Daemon, RecordedInputsReplayBitForBitThroughADeviceFaultAndItsClear) {
  const std::string dir = TempDir();
  Write(dir + "/sc.txt", "seed 4\nstand 1\nwalk natural 10\nat 3 can_reply_loss right 0.3\n");
  const int rc = RunWithCommands(
      dir,
      {"--sim", "--scenario", dir + "/sc.txt", "--start", "--loa", "0.5", "--duration", "7",
       "--commands", "--record-inputs", dir + "/log.csv", "--stats-json", dir + "/stats.json",
       "--overrun-fault-ms", "500"},
      // The clear once the fault is latched (a slow start-up must not let
      // it come first) and the replies are back; a clear restarts from
      // level 0 (it never jumps back): ask for one again.
      {{0, "wait fault=41"}, {1000, "clear"}, {700, "start"}, {100, "loa 0.5 0.1"}});
  ASSERT_EQ(rc, 0) << ReadAll(dir + "/cmd.err");
  const std::string replies = ReadAll(dir + "/cmd.out");
  ASSERT_NE(replies.find("clear: accepted"), std::string::npos) << replies;
  ASSERT_NE(replies.find("start: accepted (reason 0: assisting)"), std::string::npos) << replies;
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["fault"], 0) << "cleared";
  EXPECT_EQ(j["first_cause"], 0);
  const LogTable t = ReadLogTable(dir + "/log.csv");
  const std::size_t c_raised = t.Col("fault_raised"), c_clear = t.Col("fault_clear");
  std::size_t raised_at = 0, cleared_at = 0;
  double after_restart = 0.0;
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    if (t.rows[i][c_raised] != "0" && raised_at == 0) {
      EXPECT_EQ(t.rows[i][c_raised], "41");
      raised_at = i;
    }
    if (t.rows[i][c_clear] == "1") cleared_at = i;
    if (cleared_at > 0)
      after_restart =
          std::max(after_restart, std::abs(std::stod(t.rows[i][t.Col("tau_cmd_l_Nm")])));
  }
  ASSERT_GT(raised_at, 0u) << "the fault raised into the law is in the log";
  ASSERT_GT(cleared_at, raised_at);
  EXPECT_GT(after_restart, 0.5) << "assistance again after the clear";
  const auto rep = ReplayWholeLog(dir);
  EXPECT_EQ(rep.status, 0) << rep.err;
  EXPECT_NE(rep.err.find("reproduced bit-for-bit"), std::string::npos) << rep.err;
  EXPECT_NE(rep.err.find("(41) latched at line " + std::to_string(raised_at + 4)),
            std::string::npos)
      << rep.err;
  std::filesystem::remove_all(dir);
}

// `inject KIND ...` on --commands (the simulator's run-time faults, and the runtime's
// NaN torque): the fault latches with its number, a clear brings the daemon back.
TEST(Daemon, ShutdownWithTheCanInterfaceDownWarnsThatTheMotorsMayHoldTheirCommand) {
  const std::string dir = TempDir();
  const int rc = RunWithCommands(dir,
                                 {"--sim", "--start", "--loa", "0.3", "--commands", "--stats-json",
                                  dir + "/stats.json", "--overrun-fault-ms", "500"},
                                 {{2500, "inject can_down"}, {500, "quit"}});
  ASSERT_EQ(rc, 0) << ReadAll(dir + "/cmd.err");
  const std::string err = ReadAll(dir + "/cmd.err");
  EXPECT_NE(err.find("motor 1 did not leave motor mode"), std::string::npos) << err;
  EXPECT_NE(err.find("motor 2 did not leave motor mode"), std::string::npos) << err;
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_FALSE(j["motors_exited"].get<bool>()) << j.dump();
  EXPECT_EQ(j["fault"], 8) << j.dump();
  std::filesystem::remove_all(dir);
}

TEST(Daemon, StdinInjectLatchesTheFaultAndAClearBringsItBack) {
  const std::string dir = TempDir();
  const int rc =
      RunWithCommands(dir,
                      {"--sim", "--start", "--loa", "0.3", "--duration", "6", "--commands",
                       "--stats-json", dir + "/stats.json", "--overrun-fault-ms", "500"},
                      {{2500, "inject can_stranger 0.3"},
                       {400, "status"},
                       {0, "inject explode left"},
                       {300, "clear"},
                       {600, "status"},
                       {0, "start"},
                       {200, "inject nan_torque"},
                       {200, "status"}});
  ASSERT_EQ(rc, 0) << ReadAll(dir + "/cmd.err");
  const std::string out = ReadAll(dir + "/cmd.out");
  std::vector<std::string> lines;
  std::istringstream in(out);
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("inject", 0) == 0 || l.rfind("error", 0) == 0 || l.rfind("clear", 0) == 0 ||
        l.rfind("start", 0) == 0 || l.find("fault=") != std::string::npos)
      lines.push_back(l);
  }
  ASSERT_EQ(lines.size(), 8u) << out;
  EXPECT_EQ(lines[0], "inject: accepted (reason 0: injected)");
  EXPECT_NE(lines[1].find("fault=4 (CAN reply from unknown motor)"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("error: fault 'explode': unknown kind"), std::string::npos) << lines[2];
  EXPECT_EQ(lines[3].rfind("clear: accepted", 0), 0u) << lines[3];
  EXPECT_NE(lines[4].find("fault=0"), std::string::npos) << lines[4];
  EXPECT_EQ(lines[5].rfind("start: accepted", 0), 0u) << lines[5];
  EXPECT_EQ(lines[6], "inject: accepted (reason 0: injected)");
  EXPECT_NE(lines[7].find("fault=36"), std::string::npos) << lines[7];
  const auto j = ReadJson(dir + "/stats.json");
  EXPECT_EQ(j["fault"], 36) << j.dump();
  EXPECT_EQ(j["final_state"], "stopped");
  std::filesystem::remove_all(dir);
}

}  // namespace
