// Opening: a new database is set up (WAL, foreign keys, application id, schema); a file
// that is not ours, is damaged or is too new is refused with a clear error and left
// byte-for-byte as it was; a database of the first schema migrates.
#include <gtest/gtest.h>

#include <exotune/storage/store.hpp>
#include <fstream>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using testing::MakeParticipant;
using testing::MakeSave;
using testing::RawExec;
using testing::RawInt;
using testing::ReadBytes;
using testing::TempDir;
using testing::TestOptions;
using testing::WriteBytes;

// Open must fail with `kind`, a message naming the file, and leave the bytes alone.
void ExpectRefusedUntouched(const std::string& path, ErrorKind kind, const std::string& words) {
  const auto before = ReadBytes(path);
  try {
    Store::Open(path, TestOptions());
    FAIL() << "opened " << path;
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find(words), std::string::npos) << m;
    EXPECT_NE(m.find("left untouched"), std::string::npos) << m;
  }
  EXPECT_EQ(ReadBytes(path), before) << "the file was modified";
  EXPECT_FALSE(std::filesystem::exists(path + "-journal"));
}

TEST(Open, NewDatabaseUsesWalForeignKeysAndTheCurrentSchema) {
  TempDir dir;
  const auto path = dir.File("sub/folder/new.db");
  auto s = Store::Open(path, TestOptions());
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_EQ(s.schema_version(), kSchemaVersion);
  EXPECT_EQ(RawInt(s.handle(), "PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(RawInt(s.handle(), "PRAGMA application_id"), kApplicationId);
  EXPECT_EQ(RawInt(s.handle(), "PRAGMA foreign_keys"), 1);
  EXPECT_EQ(RawInt(s.handle(), "PRAGMA synchronous"), 2);  // FULL
  const auto r = s.Check();
  EXPECT_TRUE(r.ok);
  EXPECT_EQ(r.journal_mode, "wal");
}

TEST(Open, ForeignKeysAreEnforced) {
  TempDir dir;
  auto s = Store::Open(dir.File("fk.db"), TestOptions());
  EXPECT_NE(sqlite3_exec(s.handle(),
                         "INSERT INTO sessions (participant_id, kind, device_id, "
                         "software_version, started_us) VALUES (42, 'acclimation', 'd', 'v', 1)",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
}

TEST(Open, ReopeningKeepsEverything) {
  TempDir dir;
  const auto path = dir.File("re.db");
  {
    auto s = Store::Open(path, TestOptions());
    s.AddParticipant(MakeParticipant("P01"));
    s.SaveProfile(MakeSave("P01", std::nullopt, 1.3));
  }
  auto s = Store::Open(path, TestOptions());
  EXPECT_DOUBLE_EQ(s.LoadProfile("P01").params[controller::ParamId::kGaitKExtLeft], 1.3);
}

TEST(Open, ATextFileIsNotADatabaseAndIsLeftUntouched) {
  TempDir dir;
  const auto path = dir.File("notes.txt");
  WriteBytes(path, "participant notes, please keep\n" + std::string(300, 'x'));
  ExpectRefusedUntouched(path, ErrorKind::kNotADatabase, "is not an SQLite database");
}

TEST(Open, AShortBinaryFileIsNotADatabase) {
  TempDir dir;
  const auto path = dir.File("short.bin");
  WriteBytes(path, std::string("SQLite format 3\0", 16));  // header magic only
  ExpectRefusedUntouched(path, ErrorKind::kNotADatabase, "is not an SQLite database");
}

TEST(Open, AnotherApplicationsSqliteDatabaseIsRefusedAndLeftUntouched) {
  TempDir dir;
  const auto path = dir.File("other.db");
  RawExec(path,
          "CREATE TABLE photos (id INTEGER PRIMARY KEY, name TEXT);"
          "INSERT INTO photos (name) VALUES ('beach');");
  ExpectRefusedUntouched(path, ErrorKind::kForeign, "another application");
}

TEST(Open, AnEmptyFileBecomesANewDatabase) {
  TempDir dir;
  const auto path = dir.File("empty.db");
  WriteBytes(path, "");
  auto s = Store::Open(path, TestOptions());
  EXPECT_EQ(s.schema_version(), kSchemaVersion);
  EXPECT_TRUE(s.Check().ok);
}

// Make a populated database and return the root page of the participants table.
std::int64_t MakePopulated(const std::string& path) {
  auto s = Store::Open(path, TestOptions());
  for (int i = 0; i < 60; ++i) {
    auto p = MakeParticipant("P" + std::to_string(100 + i));
    p.notes = std::string(200, 'n');
    s.AddParticipant(p);
  }
  return RawInt(s.handle(), "SELECT rootpage FROM sqlite_schema WHERE name = 'participants'");
}

TEST(Open, ADamagedPageFailsTheIntegrityCheckAndIsLeftUntouched) {
  TempDir dir;
  const auto path = dir.File("corrupt.db");
  const auto root = MakePopulated(path);
  ASSERT_GT(root, 1);
  auto bytes = ReadBytes(path);
  const std::size_t page = 4096;
  ASSERT_GE(bytes.size(), static_cast<std::size_t>(root) * page);
  // Scribble over the participants table's root page (b-tree header and cell pointers).
  for (std::size_t i = 0; i < 64; ++i)
    bytes[(static_cast<std::size_t>(root) - 1) * page + i] = '\x7f';
  WriteBytes(path, bytes);
  ExpectRefusedUntouched(path, ErrorKind::kCorrupt, "damaged");
}

TEST(Open, ATruncatedDatabaseIsRefusedAsCorrupt) {
  TempDir dir;
  const auto path = dir.File("truncated.db");
  MakePopulated(path);
  auto bytes = ReadBytes(path);
  ASSERT_GT(bytes.size(), 4096u * 6);
  bytes.resize(4096 * 3);
  WriteBytes(path, bytes);
  ExpectRefusedUntouched(path, ErrorKind::kCorrupt, "");
}

TEST(Open, ADatabaseFromANewerExotuneIsRefusedAndLeftUntouched) {
  TempDir dir;
  const auto path = dir.File("newer.db");
  { Store::Open(path, TestOptions()); }
  RawExec(path, "PRAGMA user_version = " + std::to_string(kSchemaVersion + 1));
  ExpectRefusedUntouched(path, ErrorKind::kTooNew, "newer exotune");
}

std::string SchemaV1() {
  std::ifstream in(std::string(EXOTUNE_SOURCE_DIR) + "/tests/storage/schema_v1.sql");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(Migration, ADatabaseOfTheFirstSchemaMigratesAndKeepsItsData) {
  TempDir dir;
  const auto path = dir.File("v1.db");
  const auto v1 = SchemaV1();
  ASSERT_FALSE(v1.empty());
  // A version-1 database as the first release wrote it, with a participant, a
  // profile, a session and an event.
  RawExec(path, "PRAGMA journal_mode=WAL; BEGIN;" + v1 +
                    "PRAGMA user_version = 1;"
                    "INSERT INTO participants (code, body_mass_kg, created_us) "
                    "VALUES ('P07', 64.0, 10);"
                    "INSERT INTO profiles (participant_id, version, author, created_us, "
                    "schema_hash) VALUES (1, 1, 'alice', 11, 'cafe');"
                    "INSERT INTO profile_values VALUES (1, 'gait.k_ext.left', 2.25);"
                    "UPDATE participants SET active_version = 1;"
                    "INSERT INTO sessions (participant_id, kind, device_id, software_version, "
                    "profile_id, started_us) VALUES (1, 'refinement', 'exo-02', '0.0.9', 1, 12);"
                    "INSERT INTO events (session_id, t_us, kind, data) "
                    "VALUES (1, 13, 'note', '{\"text\": \"hello\"}');"
                    "COMMIT;");
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    EXPECT_EQ(RawInt(raw, "PRAGMA user_version"), 1);
    EXPECT_EQ(RawInt(raw, "SELECT count(*) FROM sqlite_schema WHERE name = 'recordings'"), 0);
    sqlite3_close(raw);
  }

  auto s = Store::Open(path, TestOptions());
  EXPECT_EQ(s.schema_version(), kSchemaVersion);
  EXPECT_EQ(RawInt(s.handle(), "PRAGMA user_version"), kSchemaVersion);
  EXPECT_TRUE(s.Check().ok);
  const auto p = s.LoadProfile("P07");
  EXPECT_EQ(p.meta.version, 1);
  EXPECT_EQ(p.meta.author, "alice");
  EXPECT_DOUBLE_EQ(p.params[controller::ParamId::kGaitKExtLeft], 2.25);
  EXPECT_EQ(p.defaulted_names.size(), controller::kParamCount - 1);
  const auto ev = s.ListEvents(1);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(std::get<OperatorNote>(ev[0].event.data).text, "hello");
  // What version 2 added works on the migrated file.
  const auto rec = s.StartRecording(1, 250.0);
  s.AppendChunk(rec, 0, testing::MakeWalking(10));
  EXPECT_EQ(s.ListRecordings(1).at(0).sample_count, 10);
}

TEST(Migration, ReadOnlyOpenOfAnOldDatabaseIsRefusedWithoutChangingIt) {
  TempDir dir;
  const auto path = dir.File("v1ro.db");
  RawExec(path, "BEGIN;" + SchemaV1() + "PRAGMA user_version = 1; COMMIT;");
  const auto before = ReadBytes(path);
  OpenOptions o = TestOptions();
  o.read_only = true;
  try {
    Store::Open(path, o);
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kReadOnly);
    EXPECT_NE(std::string(e.what()).find("migrated from version 1"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadBytes(path), before);
}

TEST(Migration, TheFrozenV1SchemaIsTheOneTheBuildStartsFrom) {
  // A database created by this build and one created from the frozen copy plus the
  // later migrations have the same tables and columns.
  TempDir dir;
  const auto a = dir.File("a.db");
  const auto b = dir.File("b.db");
  { Store::Open(a, TestOptions()); }
  RawExec(b, "BEGIN;" + SchemaV1() + "PRAGMA user_version = 1; COMMIT;");
  { Store::Open(b, TestOptions()); }
  auto schema_of = [](const std::string& path) {
    sqlite3* db = nullptr;
    sqlite3_open(path.c_str(), &db);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, "SELECT type, name, sql FROM sqlite_schema ORDER BY type, name", -1, &st,
                       nullptr);
    std::string out;
    while (sqlite3_step(st) == SQLITE_ROW) {
      for (int c = 0; c < 3; ++c) {
        const auto* t = sqlite3_column_text(st, c);
        out += t ? reinterpret_cast<const char*>(t) : "";
        out += "|";
      }
      out += "\n";
    }
    sqlite3_finalize(st);
    sqlite3_close(db);
    return out;
  };
  EXPECT_EQ(schema_of(a), schema_of(b));
}

TEST(Open, DefaultPathFollowsXdgDataHome) {
  const char* old = std::getenv("XDG_DATA_HOME");
  const std::string saved = old ? old : "";
  setenv("XDG_DATA_HOME", "/data/x", 1);
  EXPECT_EQ(DefaultDbPath(), "/data/x/exotune/exotune.db");
  unsetenv("XDG_DATA_HOME");
  const char* home = std::getenv("HOME");
  if (home) {
    EXPECT_EQ(DefaultDbPath(), std::string(home) + "/.local/share/exotune/exotune.db");
  }
  if (old) setenv("XDG_DATA_HOME", saved.c_str(), 1);
}

}  // namespace
}  // namespace exotune::storage
