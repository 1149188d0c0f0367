// Disk full, read-only and busy databases: a clear error, nothing saved before is lost,
// the connection stays usable, and the session writer keeps the session going in memory.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <exotune/storage/session_writer.hpp>
#include <exotune/storage/store.hpp>
#include <filesystem>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using controller::ParamId;
using testing::MakeParticipant;
using testing::MakeSave;
using testing::MakeWalking;
using testing::RawInt;
using testing::ReadBytes;
using testing::TempDir;
using testing::TestOptions;

// Cap the file at its current size: SQLite's own "disk full" (SQLITE_FULL).
void FillDisk(Store& s) {
  const auto pages = RawInt(s.handle(), "PRAGMA page_count");
  ASSERT_GT(RawInt(s.handle(), "PRAGMA max_page_count = " + std::to_string(pages)), 0);
}
void FreeDisk(Store& s) { ASSERT_GT(RawInt(s.handle(), "PRAGMA max_page_count = 1000000"), 0); }

TEST(DiskFull, SaveFailsClearlyAndEverythingSavedBeforeIsKept) {
  TempDir dir;
  auto s = Store::Open(dir.File("full.db"), TestOptions());
  s.AddParticipant(MakeParticipant("P01"));
  FillDisk(s);
  std::vector<int> saved;
  std::optional<StorageError> failure;
  for (int i = 0; i < 2000 && !failure; ++i) {
    try {
      const auto based = saved.empty() ? std::nullopt : std::optional<int>(saved.back());
      saved.push_back(s.SaveProfile(MakeSave("P01", based, 1.0 + 0.001 * i)).version);
    } catch (const StorageError& e) {
      failure = e;
    }
  }
  ASSERT_TRUE(failure.has_value()) << "the page limit was never reached";
  EXPECT_EQ(failure->kind(), ErrorKind::kDiskFull);
  EXPECT_NE(std::string(failure->what()).find("full"), std::string::npos) << failure->what();
  EXPECT_NE(std::string(failure->what()).find("P01"), std::string::npos) << failure->what();
  // Nothing half-written, nothing lost, and reads still work on the same connection.
  EXPECT_EQ(s.LatestVersion("P01").value_or(0), saved.empty() ? 0 : saved.back());
  for (std::size_t i = 0; i < saved.size(); ++i) {
    EXPECT_DOUBLE_EQ(s.LoadProfile("P01", saved[i]).params[ParamId::kGaitKExtLeft],
                     1.0 + 0.001 * static_cast<double>(i));
  }
  EXPECT_TRUE(s.Check().ok);
  // Space again: the next save gets the next number.
  FreeDisk(s);
  const auto next = s.SaveProfile(MakeSave("P01", s.LatestVersion("P01"), 2.0)).version;
  EXPECT_EQ(next, static_cast<int>(saved.size()) + 1);
}

TEST(DiskFull, SessionWriterKeepsTheSessionInMemoryAndCatchesUp) {
  TempDir dir;
  auto s = Store::Open(dir.File("full.db"), TestOptions());
  s.AddParticipant(MakeParticipant("P01"));
  const auto session = s.StartSession({"P01", SessionKind::kAcclimation, "exo", "t", {}, {}});
  SessionWriter w(&s, session.id, 250.0);
  const auto samples = MakeWalking(250 * 60);  // one minute
  FillDisk(s);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    w.Record(samples[i]);
    // Long notes, so the events do not fit in the free space of existing pages.
    if (i % 500 == 0) {
      w.Log({samples[i].t_us, OperatorNote{"mark " + std::to_string(i) + std::string(1500, '.')}});
    }
  }
  EXPECT_FALSE(w.status().healthy);
  EXPECT_EQ(w.status().last_error_kind, ErrorKind::kDiskFull);
  EXPECT_GT(w.status().pending_samples, 0u);
  EXPECT_GT(w.status().pending_events, 0u);
  EXPECT_GT(w.status().failures, 0u);
  EXPECT_EQ(w.status().dropped_samples, 0u);

  FreeDisk(s);
  EXPECT_TRUE(w.Flush());
  EXPECT_TRUE(w.status().healthy);
  EXPECT_EQ(w.status().pending_samples, 0u);
  EXPECT_EQ(w.status().stored_samples, samples.size());
  const auto events = s.ListEvents(session.id);
  ASSERT_EQ(events.size(), 30u);
  for (std::size_t k = 0; k < events.size(); ++k) {
    EXPECT_EQ(std::get<OperatorNote>(events[k].event.data).text,
              "mark " + std::to_string(k * 500) + std::string(1500, '.'));
  }
  std::vector<TelemetrySample> back;
  s.ReadRecording(*w.recording_id(), [&](std::span<const TelemetrySample> c) {
    back.insert(back.end(), c.begin(), c.end());
  });
  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t i = 0; i < back.size(); i += 997) EXPECT_EQ(back[i].t_us, samples[i].t_us);
}

TEST(DiskFull, SessionWriterMemoryIsBoundedAndDropsOldestTelemetryFirst) {
  TempDir dir;
  auto s = Store::Open(dir.File("full.db"), TestOptions());
  s.AddParticipant(MakeParticipant("P01"));
  const auto session = s.StartSession({"P01", SessionKind::kAcclimation, "exo", "t", {}, {}});
  SessionWriterOptions o;
  o.chunk_samples = 100;
  o.max_pending_samples = 1000;
  SessionWriter w(&s, session.id, 250.0, o);
  FillDisk(s);
  const auto samples = MakeWalking(5000);
  for (const auto& x : samples) w.Record(x);
  EXPECT_LE(w.status().pending_samples, 1000u + o.chunk_samples);
  EXPECT_GT(w.status().dropped_samples, 0u);
  FreeDisk(s);
  ASSERT_TRUE(w.Flush());
  std::vector<TelemetrySample> back;
  s.ReadRecording(*w.recording_id(), [&](std::span<const TelemetrySample> c) {
    back.insert(back.end(), c.begin(), c.end());
  });
  EXPECT_EQ(back.size() + w.status().dropped_samples, samples.size());
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.back().t_us, samples.back().t_us);  // the newest data survived
}

TEST(ReadOnly, OpenedReadOnlyReadsWorkWritesFailClearlyFileUnchanged) {
  TempDir dir;
  const auto path = dir.File("ro.db");
  {
    auto s = Store::Open(path, TestOptions());
    s.AddParticipant(MakeParticipant("P01"));
    s.SaveProfile(MakeSave("P01", std::nullopt, 1.1));
  }
  const auto before = ReadBytes(path);
  OpenOptions o = TestOptions();
  o.read_only = true;
  auto s = Store::Open(path, o);
  EXPECT_TRUE(s.read_only());
  EXPECT_DOUBLE_EQ(s.LoadProfile("P01").params[ParamId::kGaitKExtLeft], 1.1);
  try {
    s.SaveProfile(MakeSave("P01", 1, 1.2));
    FAIL() << "saved on a read-only database";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kReadOnly);
    EXPECT_NE(std::string(e.what()).find("read-only"), std::string::npos) << e.what();
  }
  EXPECT_THROW(s.AddParticipant(MakeParticipant("P02")), StorageError);
  EXPECT_EQ(s.LatestVersion("P01"), 1);
  EXPECT_EQ(ReadBytes(path), before);
}

// 0 when a write-protected database opens read-only, reads, and refuses a write with
// kReadOnly; otherwise the number of the step that went wrong.
int CheckWriteProtected(const std::string& path) {
  try {
    auto s = Store::Open(path, TestOptions());
    if (!s.read_only()) return 1;
    if (s.ListParticipants().size() != 1u) return 2;
    try {
      s.AddParticipant(MakeParticipant("P02"));
      return 3;
    } catch (const StorageError& e) {
      if (e.kind() != ErrorKind::kReadOnly) return 4;
    }
    return 0;
  } catch (...) {
    return 5;
  }
}

TEST(ReadOnly, AWriteProtectedFileOpensReadOnly) {
  TempDir dir;
  const auto path = dir.File("wp.db");
  {
    auto s = Store::Open(path, TestOptions());
    s.AddParticipant(MakeParticipant("P01"));
  }
  ASSERT_EQ(::chmod(path.c_str(), 0444), 0);
  if (::geteuid() != 0) {
    EXPECT_EQ(CheckWriteProtected(path), 0);
    return;
  }
  // Root ignores file permissions, so as root (CI) the check runs in a child that has
  // dropped to the unprivileged user nobody (65534), who is given the folder and file.
  constexpr uid_t kNobody = 65534;
  ASSERT_EQ(::chown(dir.path().c_str(), kNobody, kNobody), 0);
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    ASSERT_EQ(::chown(e.path().c_str(), kNobody, kNobody), 0) << e.path();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    if (::setgid(kNobody) != 0 || ::setuid(kNobody) != 0) ::_exit(90);
    ::_exit(CheckWriteProtected(path));
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0)
      << "1 not read-only, 2 read failed, 3 write accepted, 4 wrong error, 5 open failed, "
         "90 could not drop to nobody";
}

TEST(ReadOnly, DatabaseTurningReadOnlyMidSessionLosesNothing) {
  TempDir dir;
  auto s = Store::Open(dir.File("q.db"), TestOptions());
  s.AddParticipant(MakeParticipant("P01"));
  const auto session = s.StartSession({"P01", SessionKind::kRefinement, "exo", "t", {}, {}});
  SessionWriter w(&s, session.id, 250.0);
  const auto samples = MakeWalking(2500);
  for (std::size_t i = 0; i < 1000; ++i) w.Record(samples[i]);
  EXPECT_TRUE(w.Log({1, Estop{EstopSource::kButton}}));
  ASSERT_EQ(sqlite3_exec(s.handle(), "PRAGMA query_only = 1", nullptr, nullptr, nullptr),
            SQLITE_OK);
  for (std::size_t i = 1000; i < 2500; ++i) w.Record(samples[i]);
  EXPECT_FALSE(w.Log({2, FaultCleared{37, "alice"}}));
  EXPECT_FALSE(w.status().healthy);
  EXPECT_EQ(w.status().last_error_kind, ErrorKind::kReadOnly);
  ASSERT_EQ(sqlite3_exec(s.handle(), "PRAGMA query_only = 0", nullptr, nullptr, nullptr),
            SQLITE_OK);
  EXPECT_TRUE(w.Flush());
  EXPECT_EQ(s.ListEvents(session.id).size(), 2u);
  EXPECT_EQ(s.ListRecordings(session.id).at(0).sample_count, 2500);
}

TEST(Busy, AWriterHoldingTheLockGivesABusyErrorAfterTheTimeout) {
  TempDir dir;
  const auto path = dir.File("busy.db");
  auto a = Store::Open(path, TestOptions());
  a.AddParticipant(MakeParticipant("P01"));
  OpenOptions o = TestOptions();
  o.busy_timeout_ms = 100;
  auto b = Store::Open(path, o);
  ASSERT_EQ(sqlite3_exec(a.handle(), "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    b.SaveProfile(MakeSave("P01", std::nullopt));
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBusy) << e.what();
  }
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, std::chrono::milliseconds(90));
  EXPECT_LT(waited, std::chrono::seconds(3));
  // Reading is not blocked by a writer (WAL).
  EXPECT_EQ(b.ListParticipants().size(), 1u);
  ASSERT_EQ(sqlite3_exec(a.handle(), "COMMIT", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_EQ(b.SaveProfile(MakeSave("P01", std::nullopt)).version, 1);
}

}  // namespace
}  // namespace exotune::storage
