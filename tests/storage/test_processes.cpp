// Real processes on one database file: a writer killed with SIGKILL at random moments
// (the database stays intact and every save it reported is there), and two writers
// contending for the same participant's profile (no lost or silently overwritten save).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <exotune/storage/store.hpp>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using controller::ParamId;
using testing::MakeParticipant;
using testing::TempDir;

double KExtFor(int version) { return 0.5 + 0.01 * (version % 400); }  // as the writer

struct Child {
  pid_t pid = -1;
  int out_fd = -1;
  int in_fd = -1;  // the child's stdin (the contend writers wait on it to start together)
};

Child Spawn(const std::vector<std::string>& args) {
  int fds[2], in[2];
  if (::pipe2(fds, O_CLOEXEC) != 0 || ::pipe2(in, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(fds[1], 1);
    ::dup2(in[0], 0);
    ::close(fds[0]);
    ::close(fds[1]);
    ::close(in[0]);
    ::close(in[1]);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  ::close(fds[1]);
  ::close(in[0]);
  return {pid, fds[0], in[1]};
}

// Read from the child until `lines` complete lines arrived (true) or timeout / end.
bool WaitForLines(int fd, std::string* text, long lines, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::count(text->begin(), text->end(), '\n') < lines) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          end - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) return false;
    char buf[4096];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) return false;
    text->append(buf, static_cast<std::size_t>(n));
  }
  return true;
}

// Everything the child wrote until its end (the pipe keeps what a killed child wrote).
std::vector<std::string> ReadAllLines(int fd, std::string text = {}) {
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  return lines;
}

void RemoveDb(const std::string& path) {
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
}

int Iterations() {
  if (const char* e = std::getenv("EXOTUNE_CRASH_ITERATIONS")) return std::max(1, std::atoi(e));
  return 150;
}

TEST(CrashSafety, WriterKilledAtRandomMomentsLosesNoReportedSave) {
  TempDir dir;
  const auto path = dir.File("crash.db");
  const int iterations = Iterations();
  std::mt19937 rng(20250301);
  std::uniform_int_distribution<int> delay_us(0, 30000);
  std::uniform_int_distribution<int> short_delay_us(0, 8000);
  std::uniform_int_distribution<int> percent(0, 99);
  std::uniform_int_distribution<int> reports_before_kill(0, 6);
  // What the writers reported done, per database generation (the file is started
  // afresh every 10 kills, so kills also land while it is being created).
  std::map<int, double> profiles;                                       // version -> k_ext_left
  std::map<std::int64_t, std::string> events;                           // event id -> text
  std::map<std::int64_t, std::map<std::int64_t, std::int64_t>> chunks;  // rec -> seq -> t0
  int total_reports = 0, kills_after_reports = 0;

  for (int it = 0; it < iterations; ++it) {
    if (it % 10 == 0) {
      RemoveDb(path);
      profiles.clear();
      events.clear();
      chunks.clear();
    }
    // One kill in four lands at a random moment from the start (while the file is
    // created, checked, migrated). The others wait until the writer is set up and has
    // reported 0-6 operations (so a slow build, e.g. under ASan, is tested as well),
    // then a random further moment, while it saves profiles, logs events and stores
    // chunks.
    auto child = Spawn({STORAGE_WRITER_PROC, "crash", path});
    ::close(child.in_fd);  // the crash writer does not read its stdin
    std::string early;
    if (percent(rng) < 25) {
      std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    } else {
      ASSERT_TRUE(WaitForLines(child.out_fd, &early, 1 + reports_before_kill(rng), 10000))
          << "the writer did not start or stopped";
      std::this_thread::sleep_for(std::chrono::microseconds(short_delay_us(rng)));
    }
    ::kill(child.pid, SIGKILL);
    int status = 0;
    ::waitpid(child.pid, &status, 0);
    const auto lines = ReadAllLines(child.out_fd, early);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "iteration " << it << ": the writer ended by itself (status " << status << ")";
    for (const auto& l : lines) {
      std::stringstream ss(l);
      char kind = 0;
      ss >> kind;
      if (kind == 'P') {
        int v;
        double k;
        ss >> v >> k;
        profiles[v] = KExtFor(v);
      } else if (kind == 'E') {
        std::int64_t id;
        int i;
        ss >> id >> i;
        events[id] = "e" + std::to_string(i);
      } else if (kind == 'C') {
        std::int64_t rec, seq, t0;
        ss >> rec >> seq >> t0;
        chunks[rec][seq] = t0;
      }
    }
    const int reports = static_cast<int>(
        std::count_if(lines.begin(), lines.end(), [](const std::string& l) { return l != "R"; }));
    total_reports += reports;
    if (reports > 0) ++kills_after_reports;

    // The database opens (integrity check on open), passes the full check, and holds
    // everything that was reported done.
    auto store = Store::Open(path);
    const auto report = store.Check(IntegrityCheck::kFull);
    ASSERT_TRUE(report.ok) << "iteration " << it << ": "
                           << (report.problems.empty() ? "" : report.problems[0]);
    if (profiles.empty()) continue;
    const auto list = store.ListProfiles("C01");
    ASSERT_GE(list.size(), profiles.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      ASSERT_EQ(list[i].version, static_cast<int>(i) + 1) << "versions have a gap";
    }
    for (const auto& [v, k] : profiles) {
      const auto p = store.LoadProfile("C01", v);
      ASSERT_DOUBLE_EQ(p.params[ParamId::kGaitKExtLeft], k) << "iteration " << it << " v" << v;
      ASSERT_EQ(p.meta.feedback_note, "v" + std::to_string(v));
    }
    for (const auto& [id, text] : events) {
      sqlite3_stmt* st = nullptr;
      sqlite3_prepare_v2(store.handle(), "SELECT kind, data FROM events WHERE id = ?", -1, &st,
                         nullptr);
      sqlite3_bind_int64(st, 1, id);
      ASSERT_EQ(sqlite3_step(st), SQLITE_ROW) << "event " << id << " reported but missing";
      const auto data =
          EventDataFromJson(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)),
                            reinterpret_cast<const char*>(sqlite3_column_text(st, 1)));
      sqlite3_finalize(st);
      ASSERT_EQ(std::get<OperatorNote>(data).text, text);
    }
    for (const auto& [rec, seqs] : chunks) {
      std::vector<TelemetrySample> all;
      store.ReadRecording(rec, [&](std::span<const TelemetrySample> c) {
        all.insert(all.end(), c.begin(), c.end());
      });
      for (const auto& [seq, t0] : seqs) {
        ASSERT_GE(all.size(), static_cast<std::size_t>(seq + 1) * 50);
        ASSERT_EQ(all[static_cast<std::size_t>(seq) * 50].t_us, t0);
      }
    }
  }
  // The kills must have hit a working writer, not only its start-up.
  EXPECT_GT(kills_after_reports, iterations / 3);
  EXPECT_GT(total_reports, iterations);
  std::printf("[crash] %d kills, %d after the first report, %d reports verified\n", iterations,
              kills_after_reports, total_reports);
}

TEST(TwoProcesses, ContendingSavesAreAllKeptAndConflictsAreDetected) {
  TempDir dir;
  const auto path = dir.File("two.db");
  {
    auto s = Store::Open(path);
    s.AddParticipant(MakeParticipant("C01"));
  }
  constexpr int kEach = 60;
  auto a = Spawn({STORAGE_WRITER_PROC, "contend", path, "alice", std::to_string(kEach)});
  auto b = Spawn({STORAGE_WRITER_PROC, "contend", path, "bob", std::to_string(kEach)});
  // Both open the database and say R; then both are let go at once, so that a slow start
  // of one (a loaded machine) cannot let the other finish first and the two never overlap.
  std::string ra, rb;
  ASSERT_TRUE(WaitForLines(a.out_fd, &ra, 1, 20000)) << ra;
  ASSERT_TRUE(WaitForLines(b.out_fd, &rb, 1, 20000)) << rb;
  ASSERT_EQ(ra, "R\n");
  ASSERT_EQ(rb, "R\n");
  ASSERT_EQ(::write(a.in_fd, "g", 1), 1);
  ASSERT_EQ(::write(b.in_fd, "g", 1), 1);
  ::close(a.in_fd);
  ::close(b.in_fd);
  const auto la = ReadAllLines(a.out_fd, ra);
  const auto lb = ReadAllLines(b.out_fd, rb);
  int sa = 0, sb = 0;
  ::waitpid(a.pid, &sa, 0);
  ::waitpid(b.pid, &sb, 0);
  ASSERT_TRUE(WIFEXITED(sa) && WEXITSTATUS(sa) == 0);
  ASSERT_TRUE(WIFEXITED(sb) && WEXITSTATUS(sb) == 0);

  std::map<int, std::string> saved_by;
  int conflicts = 0;
  auto take = [&](const std::vector<std::string>& lines, const std::string& who) {
    for (const auto& l : lines) {
      if (l[0] == 'P') {
        const int v = std::stoi(l.substr(2));
        EXPECT_TRUE(saved_by.emplace(v, who).second) << "version " << v << " reported twice";
      } else if (l[0] == 'X') {
        ++conflicts;
      }
    }
  };
  take(la, "alice");
  take(lb, "bob");
  ASSERT_EQ(saved_by.size(), 2u * kEach);

  auto store = Store::Open(path);
  EXPECT_TRUE(store.Check(IntegrityCheck::kFull).ok);
  const auto list = store.ListProfiles("C01");
  ASSERT_EQ(list.size(), 2u * kEach) << "a save was lost";
  for (std::size_t i = 0; i < list.size(); ++i) {
    const auto& m = list[i];
    EXPECT_EQ(m.version, static_cast<int>(i) + 1);
    EXPECT_EQ(m.author, saved_by[m.version]);
    // Every save was based on the version right before it: none overwrote another.
    if (m.version > 1) {
      EXPECT_EQ(m.parent_version, m.version - 1);
    }
  }
  EXPECT_GT(conflicts, 0) << "the two writers never overlapped; the test proved nothing";
  std::printf("[two processes] %d saves, %d conflicts detected and retried\n", 2 * kEach,
              conflicts);
}

TEST(TwoProcesses, TwoConnectionsCreatingOneNewFileAtOnceBothSucceed) {
  TempDir dir;
  const auto path = dir.File("race.db");
  for (int round = 0; round < 10; ++round) {
    RemoveDb(path);
    std::vector<std::thread> threads;
    std::atomic<int> ok{0};
    for (int t = 0; t < 2; ++t) {
      threads.emplace_back([&] {
        try {
          auto s = Store::Open(path);
          if (s.schema_version() == kSchemaVersion) ++ok;
        } catch (const StorageError& e) {
          ADD_FAILURE() << e.what();
        }
      });
    }
    for (auto& t : threads) t.join();
    EXPECT_EQ(ok.load(), 2);
  }
}

}  // namespace
}  // namespace exotune::storage
