// Export of a session to CSV and of a profile to JSON, and import of profiles
// (validated like stored ones).
#include <gtest/gtest.h>

#include <exotune/io/param_file.hpp>
#include <exotune/storage/export.hpp>
#include <exotune/storage/session_writer.hpp>
#include <nlohmann/json.hpp>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using controller::ParamId;
using testing::MakeParticipant;
using testing::MakeSave;
using testing::MakeWalking;
using testing::ReadBytes;
using testing::TempDir;
using testing::TestOptions;
using testing::WriteBytes;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

class ExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_.emplace(Store::Open(dir_.File("x.db"), TestOptions()));
    store_->AddParticipant(MakeParticipant("P01"));
    store_->SaveProfile(MakeSave("P01", std::nullopt, 1.4));
  }
  Store& store() { return *store_; }
  TempDir dir_;
  std::optional<Store> store_;
};

TEST_F(ExportTest, SessionCsvHasEveryEventAndEverySampleInOrder) {
  const auto s = store().StartSession({"P01", SessionKind::kRefinement, "exo-01", "t", 1, {}});
  auto samples = MakeWalking(600);
  samples[5].side[1].tau_meas_Nm = std::nanf("");
  samples[6].fault = 37;
  {
    SessionWriter w(&store(), s.id, 250.0);
    for (const auto& x : samples) w.Record(x);
    w.Log({100, FeedbackNote{"too late, \"pulls\" on stairs", 1}});
    w.Log({200, MakeFaultEvent(controller::Fault::kEstop)});
    ASSERT_TRUE(w.Flush());
  }
  store().EndSession(s.id);
  const auto e = ExportSessionCsv(store(), s.id, dir_.File("out"));
  EXPECT_EQ(e.events, 2u);
  EXPECT_EQ(e.samples, samples.size());

  const auto tele = Lines(ReadBytes(e.telemetry_csv));
  ASSERT_EQ(tele.size(), samples.size() + 1);
  const auto header = Fields(tele[0]);
  ASSERT_EQ(header.size(), 3 + kFloatChannels + 3);
  EXPECT_EQ(header[3], "left_hip_rad");
  EXPECT_EQ(header[3 + kFloatChannels], "fault");
  const auto row5 = Fields(tele[6]);
  ASSERT_EQ(row5.size(), header.size());
  EXPECT_EQ(std::stoll(row5[1]), samples[5].t_us);
  EXPECT_EQ(row5[3 + 9], "");  // right_tau_meas_Nm was NaN
  EXPECT_NEAR(std::stod(row5[3]), samples[5].side[0].hip_rad, 1e-4);
  EXPECT_EQ(Fields(tele[7])[3 + kFloatChannels], "37");
  const auto first = Fields(tele[1]);
  EXPECT_EQ(first[2], "0.000000");
  EXPECT_EQ(first[3 + kFloatChannels + 1], "1");  // left heel strike at sample 0

  const auto ev = Lines(ReadBytes(e.events_csv));
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[0], "event_id,t_us,time_utc,kind,description,data");
  EXPECT_NE(ev[1].find(",feedback,\"feedback: too late, \"\"pulls\"\" on stairs\","),
            std::string::npos)
      << ev[1];
  EXPECT_NE(ev[2].find(",fault,"), std::string::npos);

  const auto meta = ReadBytes(e.session_csv);
  EXPECT_NE(meta.find("participant,P01\n"), std::string::npos);
  EXPECT_NE(meta.find("kind,refinement\n"), std::string::npos);
  EXPECT_NE(meta.find("profile_version,1\n"), std::string::npos);
  // No temporary files left behind.
  for (const auto& f : std::filesystem::directory_iterator(dir_.File("out"))) {
    EXPECT_EQ(f.path().string().find(".tmp."), std::string::npos) << f.path();
  }
}

TEST_F(ExportTest, ExportOfAMissingSessionIsNotFound) {
  try {
    ExportSessionCsv(store(), 42, dir_.File("out"));
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kNotFound);
  }
}

TEST_F(ExportTest, ProfileJsonIsAParameterFileThatParamsIoReads) {
  const auto p = store().LoadProfile("P01");
  const auto text = ProfileToJsonText(p);
  const auto doc = nlohmann::json::parse(text);
  EXPECT_EQ(doc["schema_hash"], io::SchemaHashHex());
  EXPECT_EQ(doc["provenance"]["participant"], "P01");
  EXPECT_EQ(doc["provenance"]["version"], 1);
  EXPECT_EQ(doc["provenance"]["author"], "alice");
  const auto back = io::ParamsFromJson(doc);  // the strict reader of the design tool
  EXPECT_EQ(back.params, p.params);
  EXPECT_TRUE(back.defaulted.empty());
}

TEST_F(ExportTest, ExportThenImportMakesANewVersionWithTheSameValues) {
  const auto path = dir_.File("p01.json");
  WriteFileAtomically(path, ProfileToJsonText(store().LoadProfile("P01")));
  store().AddParticipant(MakeParticipant("P02"));
  ImportRequest r;
  r.participant_code = "P02";
  r.file = path;
  r.author = "carol";
  const auto res = ImportProfile(store(), r);
  EXPECT_EQ(res.meta.version, 1);
  EXPECT_TRUE(res.schema_matches);
  EXPECT_TRUE(res.unknown_names.empty());
  EXPECT_TRUE(res.defaulted_names.empty());
  EXPECT_EQ(res.meta.source, "import:p01.json");
  EXPECT_EQ(res.meta.feedback_note, "imported from p01.json");
  EXPECT_EQ(store().LoadProfile("P02").params, store().LoadProfile("P01").params);
  // Importing again on top of it is based on the latest version.
  EXPECT_EQ(ImportProfile(store(), r).meta.parent_version, 1);
}

TEST_F(ExportTest, ImportReportsUnknownAndDefaultedNamesAndAnotherTable) {
  const auto path = dir_.File("old.json");
  WriteBytes(path, R"({"schema_hash": "0123456789abcdef",
                      "params": {"gait.k_ext.left": 2.0, "gait.old_knob": 1.0}})");
  ImportRequest r;
  r.participant_code = "P01";
  r.file = path;
  r.author = "carol";
  const auto res = ImportProfile(store(), r);
  EXPECT_EQ(res.unknown_names, std::vector<std::string>{"gait.old_knob"});
  EXPECT_EQ(res.defaulted_names.size(), controller::kParamCount - 1);
  EXPECT_FALSE(res.schema_matches);
  EXPECT_EQ(res.meta.version, 2);
  EXPECT_DOUBLE_EQ(store().LoadProfile("P01").params[ParamId::kGaitKExtLeft], 2.0);
}

TEST_F(ExportTest, ImportOfAnOutOfRangeValueIsRefusedAndNothingIsSaved) {
  const auto path = dir_.File("bad.json");
  WriteBytes(path, R"({"params": {"output.torque_limit": 40.0}})");
  ImportRequest r;
  r.participant_code = "P01";
  r.file = path;
  r.author = "carol";
  try {
    ImportProfile(store(), r);
    FAIL();
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kInvalid);
    EXPECT_NE(std::string(e.what()).find("output.torque_limit"), std::string::npos) << e.what();
  }
  WriteBytes(path, R"({"params": {"output.torque_limit": "high"}})");
  EXPECT_THROW(ImportProfile(store(), r), StorageError);
  WriteBytes(path, "{ not json");
  EXPECT_THROW(ImportProfile(store(), r), StorageError);
  EXPECT_EQ(store().LatestVersion("P01"), 1);
}

TEST_F(ExportTest, ImportBasedOnAStaleVersionIsAConflict) {
  const auto path = dir_.File("p.json");
  WriteFileAtomically(path, ProfileToJsonText(store().LoadProfile("P01")));
  store().SaveProfile(MakeSave("P01", 1, 1.9, "bob"));
  ImportRequest r;
  r.participant_code = "P01";
  r.file = path;
  r.author = "carol";
  r.based_on_latest = false;
  r.based_on_version = 1;
  EXPECT_THROW(ImportProfile(store(), r), ConflictError);
  EXPECT_EQ(store().LatestVersion("P01"), 2);
}

}  // namespace
}  // namespace exotune::storage
