// Participants and versioned profiles: immutable versions with parents, the active
// version, validation on the way in and on the way back, optimistic conflicts, diff.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <exotune/io/param_file.hpp>
#include <exotune/storage/store.hpp>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using controller::ParamId;
using controller::ParamSet;
using testing::MakeParticipant;
using testing::MakeSave;
using testing::TempDir;
using testing::TestOptions;

class ProfilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_.emplace(Store::Open(dir_.File("p.db"), TestOptions()));
    store_->AddParticipant(MakeParticipant("P01"));
  }
  Store& store() { return *store_; }
  TempDir dir_;
  std::optional<Store> store_;
};

ErrorKind KindOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const StorageError& e) {
    return e.kind();
  }
  return ErrorKind::kInternal;  // stands for "did not throw"
}

// Every statement SQLite runs on the store's connection, as text.
int TraceStatement(unsigned, void* ctx, void* p, void*) {
  const char* sql = sqlite3_sql(static_cast<sqlite3_stmt*>(p));
  if (sql != nullptr) static_cast<std::vector<std::string>*>(ctx)->push_back(sql);
  return 0;
}

TEST_F(ProfilesTest, AProfileCommitsWithSynchronousFull) {
  std::vector<std::string> sql;
  ASSERT_EQ(sqlite3_trace_v2(store().handle(), SQLITE_TRACE_STMT, TraceStatement, &sql), SQLITE_OK);
  store().SaveProfile(MakeSave("P01", std::nullopt, 1.0));
  sqlite3_trace_v2(store().handle(), 0, nullptr, nullptr);
  // The last durability set before the save's COMMIT is FULL (an fsync of the WAL at
  // commit), whatever the connection used for telemetry before.
  std::string durability;
  bool committed = false;
  for (const auto& s : sql) {
    if (s.find("PRAGMA synchronous") != std::string::npos) durability = s;
    if (s == "COMMIT") {
      committed = true;
      break;
    }
  }
  ASSERT_TRUE(committed) << sql.size() << " statements, no COMMIT";
  EXPECT_EQ(durability, "PRAGMA synchronous=FULL");
}

TEST_F(ProfilesTest, ParticipantCodeMassAndHeightAreValidated) {
  EXPECT_EQ(KindOf([&] { store().AddParticipant(MakeParticipant("Jane Doe")); }),
            ErrorKind::kInvalid);
  EXPECT_EQ(KindOf([&] { store().AddParticipant(MakeParticipant("", 70)); }), ErrorKind::kInvalid);
  EXPECT_EQ(KindOf([&] { store().AddParticipant(MakeParticipant("P02", 15.0)); }),
            ErrorKind::kInvalid);
  EXPECT_EQ(KindOf([&] { store().AddParticipant(MakeParticipant("P01")); }), ErrorKind::kInvalid);
  auto tall = MakeParticipant("P03");
  tall.height_m = 3.0;
  EXPECT_EQ(KindOf([&] { store().AddParticipant(tall); }), ErrorKind::kInvalid);
  EXPECT_EQ(store().ListParticipants().size(), 1u);
  const auto p = store().GetParticipant("P01");
  EXPECT_DOUBLE_EQ(p.body_mass_kg, 72.5);
  EXPECT_DOUBLE_EQ(*p.height_m, 1.74);
}

TEST_F(ProfilesTest, EverySaveIsANewVersionWithItsParentAndBecomesActive) {
  const auto v1 = store().SaveProfile(MakeSave("P01", std::nullopt, 1.0));
  const auto v2 = store().SaveProfile(MakeSave("P01", 1, 1.5, "bob"));
  EXPECT_EQ(v1.version, 1);
  EXPECT_FALSE(v1.parent_version.has_value());
  EXPECT_EQ(v2.version, 2);
  EXPECT_EQ(v2.parent_version, 1);
  EXPECT_EQ(v2.author, "bob");
  EXPECT_EQ(v2.feedback_note, "k_ext.left 1.500000");
  EXPECT_EQ(v2.schema_hash, io::SchemaHashHex());
  EXPECT_TRUE(v2.active);
  EXPECT_EQ(store().GetParticipant("P01").active_version, 2);
  EXPECT_DOUBLE_EQ(store().LoadProfile("P01", 1).params[ParamId::kGaitKExtLeft], 1.0);
  EXPECT_DOUBLE_EQ(store().LoadProfile("P01").params[ParamId::kGaitKExtLeft], 1.5);
  const auto list = store().ListProfiles("P01");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_FALSE(list[0].active);
  EXPECT_TRUE(list[1].active);
}

TEST_F(ProfilesTest, EveryParameterValueRoundTripsExactly) {
  auto r = MakeSave("P01", std::nullopt);
  for (std::size_t i = 0; i < controller::kParamCount; ++i) {
    const auto& s = controller::kParamTable[i];
    r.params.values[i] = s.min + (s.max - s.min) * (0.1 + 0.8 * static_cast<double>(i) / 50.0);
  }
  r.params[ParamId::kDescentThighMin] = -0.3;
  r.params[ParamId::kDescentThighMax] = 0.4;
  ASSERT_TRUE(controller::ValidateSet(r.params).ok());
  store().SaveProfile(r);
  const auto p = store().LoadProfile("P01", 1);
  EXPECT_EQ(p.params, r.params);
  EXPECT_TRUE(p.unknown_names.empty());
  EXPECT_TRUE(p.defaulted_names.empty());
  EXPECT_TRUE(p.schema_matches);
}

TEST_F(ProfilesTest, SavingMakeActiveFalseKeepsTheActiveVersion) {
  store().SaveProfile(MakeSave("P01", std::nullopt, 1.0));
  auto r = MakeSave("P01", 1, 2.0);
  r.make_active = false;
  store().SaveProfile(r);
  EXPECT_EQ(store().GetParticipant("P01").active_version, 1);
  store().SetActiveVersion("P01", 2);
  EXPECT_EQ(store().LoadProfile("P01").meta.version, 2);
  EXPECT_EQ(KindOf([&] { store().SetActiveVersion("P01", 9); }), ErrorKind::kNotFound);
}

TEST_F(ProfilesTest, AnOutOfRangeSetIsRefusedAndNothingIsSaved) {
  auto r = MakeSave("P01", std::nullopt, 9.0);  // gait.k_ext.left max is 5
  try {
    store().SaveProfile(r);
    FAIL() << "expected a refusal";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalid);
    EXPECT_NE(std::string(e.what()).find("gait.k_ext.left"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("above maximum"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(store().LatestVersion("P01").has_value());
}

TEST_F(ProfilesTest, VersionsAreImmutableInTheDatabaseItself) {
  store().SaveProfile(MakeSave("P01", std::nullopt));
  sqlite3* db = store().handle();
  EXPECT_NE(sqlite3_exec(db, "UPDATE profiles SET author = 'mallory'", nullptr, nullptr, nullptr),
            SQLITE_OK);
  EXPECT_NE(sqlite3_exec(db, "UPDATE profile_values SET value = 4", nullptr, nullptr, nullptr),
            SQLITE_OK);
  EXPECT_NE(sqlite3_exec(db, "DELETE FROM profile_values", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_NE(sqlite3_exec(db, "DELETE FROM profiles", nullptr, nullptr, nullptr), SQLITE_OK);
  const auto p = store().LoadProfile("P01", 1);
  EXPECT_EQ(p.meta.author, "alice");
  EXPECT_DOUBLE_EQ(p.params[ParamId::kGaitKExtLeft], 1.2);
}

TEST_F(ProfilesTest, ASaveBasedOnAStaleVersionIsAConflictNamingTheOtherSave) {
  store().SaveProfile(MakeSave("P01", std::nullopt, 1.0));
  // Two consoles read version 1; the second one saves first.
  auto other = Store::Open(dir_.File("p.db"), TestOptions());
  other.SaveProfile(MakeSave("P01", 1, 1.7, "bob"));
  try {
    store().SaveProfile(MakeSave("P01", 1, 2.2, "alice"));
    FAIL() << "a stale save was accepted";
  } catch (const ConflictError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kConflict);
    EXPECT_EQ(e.latest_version(), 2);
    EXPECT_EQ(e.latest_author(), "bob");
    EXPECT_NE(std::string(e.what()).find("version 2 was saved by bob"), std::string::npos)
        << e.what();
  }
  const auto latest = store().LoadProfile("P01");
  EXPECT_EQ(latest.meta.version, 2);
  EXPECT_DOUBLE_EQ(latest.params[ParamId::kGaitKExtLeft], 1.7);
  // Rebased on what is there now, the save goes through.
  EXPECT_EQ(store().SaveProfile(MakeSave("P01", 2, 2.2)).version, 3);
}

TEST_F(ProfilesTest, TwoFirstProfilesConflictToo) {
  store().SaveProfile(MakeSave("P01", std::nullopt, 1.0, "bob"));
  EXPECT_THROW(store().SaveProfile(MakeSave("P01", std::nullopt, 1.1)), ConflictError);
  EXPECT_THROW(store().SaveProfile(MakeSave("P01", 5, 1.1)), ConflictError);
  EXPECT_EQ(store().ListProfiles("P01").size(), 1u);
}

// Rows as a build with a different parameter table would have written them.
void InsertRawProfile(sqlite3* db, const std::vector<std::pair<std::string, double>>& values,
                      const std::string& hash = "0000000000000000") {
  const std::string ins =
      "INSERT INTO profiles (participant_id, version, author, created_us, schema_hash) "
      "VALUES (1, 1, 'old-build', 1, '" +
      hash + "')";
  ASSERT_EQ(sqlite3_exec(db, ins.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  for (const auto& [n, v] : values) {
    const std::string q = "INSERT INTO profile_values VALUES ((SELECT max(id) FROM profiles), '" +
                          n + "', " + std::to_string(v) + ")";
    ASSERT_EQ(sqlite3_exec(db, q.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << q;
  }
}

TEST_F(ProfilesTest, LoadReportsUnknownNamesAndDefaultsMissingOnes) {
  std::vector<std::pair<std::string, double>> values;
  for (const auto& s : controller::kParamTable) {
    if (s.name != "gait.w_ext") values.emplace_back(std::string(s.name), s.default_value);
  }
  values.emplace_back("gait.retired_gain", 3.0);
  values[0].second = 2.5;  // gait.k_ext.left
  InsertRawProfile(store().handle(), values);
  const auto p = store().LoadProfile("P01", 1);
  EXPECT_EQ(p.unknown_names, std::vector<std::string>{"gait.retired_gain"});
  EXPECT_EQ(p.defaulted_names, std::vector<std::string>{"gait.w_ext"});
  EXPECT_DOUBLE_EQ(p.params[ParamId::kGaitWExt],
                   controller::Spec(ParamId::kGaitWExt).default_value);
  EXPECT_DOUBLE_EQ(p.params[ParamId::kGaitKExtLeft], 2.5);
  EXPECT_FALSE(p.schema_matches);
}

TEST_F(ProfilesTest, LoadRefusesAStoredValueOutOfRange) {
  InsertRawProfile(store().handle(), {{"gait.k_ext.left", 12.0}});
  try {
    store().LoadProfile("P01", 1);
    FAIL() << "an out-of-range profile was loaded";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalid);
    const std::string m = e.what();
    EXPECT_NE(m.find("gait.k_ext.left"), std::string::npos) << m;
    EXPECT_NE(m.find("allowed 0 .. 5"), std::string::npos) << m;
  }
}

TEST_F(ProfilesTest, DiffListsChangedParametersInTableOrderWithOldAndNew) {
  store().SaveProfile(MakeSave("P01", std::nullopt, 1.0));
  auto r = MakeSave("P01", 1, 1.4);
  r.params[ParamId::kGaitThetaExtEqLeft] = 0.1;
  store().SaveProfile(r);
  const auto d = store().DiffProfiles("P01", 1, 2);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].name, "gait.k_ext.left");
  EXPECT_DOUBLE_EQ(*d[0].old_value, 1.0);
  EXPECT_DOUBLE_EQ(*d[0].new_value, 1.4);
  ASSERT_NE(d[0].spec, nullptr);
  EXPECT_EQ(d[0].spec->unit, "N·m/kg/rad");
  EXPECT_EQ(d[1].name, "gait.theta_ext_eq.left");
  EXPECT_EQ(d[1].spec->display_unit, "deg");
  EXPECT_TRUE(store().DiffProfiles("P01", 2, 2).empty());
  EXPECT_EQ(KindOf([&] { store().DiffProfiles("P01", 1, 7); }), ErrorKind::kNotFound);
}

TEST_F(ProfilesTest, UnknownParticipantIsNotFound) {
  EXPECT_EQ(KindOf([&] { store().SaveProfile(MakeSave("P99", std::nullopt)); }),
            ErrorKind::kNotFound);
  EXPECT_EQ(KindOf([&] { store().LoadProfile("P99"); }), ErrorKind::kNotFound);
  EXPECT_EQ(KindOf([&] { store().LoadProfile("P01"); }), ErrorKind::kNotFound);  // no profile
}

TEST_F(ProfilesTest, SessionsRecordKindDeviceSoftwareProfileAndTimes) {
  store().SaveProfile(MakeSave("P01", std::nullopt));
  const auto s =
      store().StartSession({"P01", SessionKind::kAcclimation, "exo-01", "0.1.0+abc", 1, 1'000'000});
  EXPECT_EQ(s.participant_code, "P01");
  EXPECT_EQ(s.kind, SessionKind::kAcclimation);
  EXPECT_EQ(s.device_id, "exo-01");
  EXPECT_EQ(s.software_version, "0.1.0+abc");
  EXPECT_EQ(s.profile_version, 1);
  EXPECT_EQ(s.started_us, 1'000'000);
  EXPECT_FALSE(s.ended_us.has_value());
  store().EndSession(s.id, 5'000'000);
  EXPECT_EQ(store().GetSession(s.id).ended_us, 5'000'000);
  EXPECT_EQ(KindOf([&] { store().EndSession(s.id); }), ErrorKind::kInvalid);  // already ended
  EXPECT_EQ(KindOf([&] {
              store().StartSession({"P01", SessionKind::kRefinement, "exo-01", "x", 4, {}});
            }),
            ErrorKind::kNotFound);
  EXPECT_EQ(store().ListSessions("P01").size(), 1u);
  EXPECT_EQ(store().GetParticipant("P01").session_count, 1);
}

}  // namespace
}  // namespace exotune::storage
