// The console's records in a real database file: StorageRecordStore over the storage
// library, checked by reading the file back with the storage library itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <exotune/io/normative_csv.hpp>
#include <exotune/storage/store.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "../storage/storage_test_util.hpp"
#include "console_app.hpp"
#include "console_rig.hpp"
#include "local_sim_source.hpp"
#include "storage_record_store.hpp"

namespace exotune::console {
namespace {

using controller::ParamId;
using storage::testing::ReadBytes;
using storage::testing::TempDir;
using storage::testing::WriteBytes;
namespace in = ui::intent;
namespace st = exotune::storage;

using testing::Normative;

std::unique_ptr<StorageRecordStore> OpenAdapter(const std::string& path,
                                                const std::string& export_dir = "") {
  StorageStoreOptions o;
  o.export_dir = export_dir;
  o.open.clock_us = storage::testing::FakeClock();
  return StorageRecordStore::Open(path, o);
}

VersionRecord MakeVersion(int parent, double k_ext_left, const std::string& note) {
  VersionRecord v;
  v.parent = parent;
  v.author = "alice";
  v.note = note;
  v.params = controller::ParamSet::Defaults();
  v.params[ParamId::kGaitKExtLeft] = k_ext_left;
  return v;
}

std::vector<std::string> Kinds(const std::vector<st::StoredEvent>& events) {
  std::vector<std::string> out;
  for (const auto& e : events) out.emplace_back(st::KindName(e.event.data));
  return out;
}

template <class T>
const T* FindEvent(const std::vector<st::StoredEvent>& events) {
  for (const auto& e : events)
    if (const T* x = std::get_if<T>(&e.event.data)) return x;
  return nullptr;
}

TEST(StorageRecordStore,
     ParticipantVersionsSessionAndEventsAreInTheFileAsTheStorageLibraryReadsIt) {
  TempDir dir;
  const std::string db = dir.File("study.db");
  {
    auto s = OpenAdapter(db);
    s->CreateParticipant({"P01", 68.5, 1.72});
    EXPECT_EQ(s->SaveVersion("P01", MakeVersion(0, 1.3, "first fit")), 1);
    EXPECT_EQ(s->SaveVersion("P01", MakeVersion(1, 1.6, "pulls too little")), 2);
    const int session = s->StartSession("P01", 10.0, {SessionKind::kRefinement, "exo-01"});
    EventRecord loa{10.5, "loa", "LoA target 40 % at 5.0 %/s", {}};
    loa.detail.loa = EventDetail::Loa{0.4, 0.05};
    s->AddEvent(session, loa);
    EventRecord fault{11.0, "fault", "Fault: IMU left stale", {}};
    fault.detail.fault =
        EventDetail::Fault{static_cast<std::uint16_t>(controller::Fault::kImuStaleLeft), false};
    s->AddEvent(session, fault);
    s->AddEvent(session, {11.5, "feedback", "too strong on the stairs", {}});
    s->AddEvent(session, {12.0, "sim", "Simulated activity: stair ascent", {}});
    s->EndSession(session, 20.0);
  }

  // Read back with the storage library, not the adapter.
  st::Store s = st::Store::Open(db);
  const auto p = s.GetParticipant("P01");
  EXPECT_DOUBLE_EQ(p.body_mass_kg, 68.5);
  ASSERT_TRUE(p.height_m.has_value());
  EXPECT_DOUBLE_EQ(*p.height_m, 1.72);
  EXPECT_EQ(p.active_version, 2);
  const auto versions = s.ListProfiles("P01");
  ASSERT_EQ(versions.size(), 2u);
  EXPECT_FALSE(versions[0].parent_version.has_value());
  EXPECT_EQ(versions[1].parent_version, 1);
  EXPECT_EQ(versions[1].author, "alice");
  EXPECT_EQ(versions[1].feedback_note, "pulls too little");
  EXPECT_TRUE(versions[1].active);
  EXPECT_DOUBLE_EQ(s.LoadProfile("P01", 1).params[ParamId::kGaitKExtLeft], 1.3);
  EXPECT_DOUBLE_EQ(s.LoadProfile("P01").params[ParamId::kGaitKExtLeft], 1.6);

  const auto sessions = s.ListSessions("P01");
  ASSERT_EQ(sessions.size(), 1u);
  EXPECT_EQ(sessions[0].kind, st::SessionKind::kRefinement);
  EXPECT_EQ(sessions[0].device_id, "exo-01");
  EXPECT_EQ(sessions[0].profile_version, 2);
  ASSERT_TRUE(sessions[0].ended_us.has_value());
  // Console seconds map onto wall-clock microseconds: 10 s of session, 10 s apart.
  EXPECT_EQ(*sessions[0].ended_us - sessions[0].started_us, 10'000'000);

  const auto events = s.ListEvents(sessions[0].id);
  const std::vector<std::string> expected = {"loa_change", "fault", "feedback", "note"};
  EXPECT_EQ(Kinds(events), expected);
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].event.t_us - sessions[0].started_us, 500'000);
  const auto* l = FindEvent<st::LoaChange>(events);
  ASSERT_NE(l, nullptr);
  EXPECT_DOUBLE_EQ(l->requested_target, 0.4);
  EXPECT_DOUBLE_EQ(l->requested_rate_per_s, 0.05);
  const auto* f = FindEvent<st::FaultEvent>(events);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->code, static_cast<std::uint16_t>(controller::Fault::kImuStaleLeft));
  const auto* fb = FindEvent<st::FeedbackNote>(events);
  ASSERT_NE(fb, nullptr);
  EXPECT_EQ(fb->text, "too strong on the stairs");
  const auto* n = FindEvent<st::OperatorNote>(events);
  ASSERT_NE(n, nullptr);
  EXPECT_EQ(n->text, "[sim] Simulated activity: stair ascent");
}

TEST(StorageRecordStore, ReopenedItReadsBackParticipantsVersionsAndConsoleEventKinds) {
  TempDir dir;
  const std::string db = dir.File("study.db");
  int session = 0;
  {
    auto s = OpenAdapter(db);
    s->CreateParticipant({"P02", 80.0, 1.8});
    s->SaveVersion("P02", MakeVersion(0, 1.4, "start"));
    session = s->StartSession("P02", 0.0, {});
    s->AddEvent(session, {1.0, "session", "Session started with P02", {}});
    EventRecord stop{2.0, "estop", "STOP pressed", {}};
    stop.detail.estop = EventDetail::EstopSource::kConsole;
    s->AddEvent(session, stop);
  }
  auto s = OpenAdapter(db);
  const auto participants = s->Participants();
  ASSERT_EQ(participants.size(), 1u);
  EXPECT_EQ(participants[0].code, "P02");
  EXPECT_DOUBLE_EQ(participants[0].body_mass_kg, 80.0);
  const auto versions = s->Versions("P02");
  ASSERT_EQ(versions.size(), 1u);
  EXPECT_EQ(versions[0].note, "start");
  EXPECT_DOUBLE_EQ(versions[0].params[ParamId::kGaitKExtLeft], 1.4);
  const auto events = s->Events(session);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, "session");
  EXPECT_EQ(events[0].text, "Session started with P02");
  EXPECT_EQ(events[1].kind, "estop");
  EXPECT_EQ(events[1].detail.estop, EventDetail::EstopSource::kConsole);
  EXPECT_NEAR(events[1].t_s - events[0].t_s, 1.0, 1e-6);
}

TEST(StorageRecordStore, ADuplicateParticipantIsRefusedNamingTheCode) {
  TempDir dir;
  auto s = OpenAdapter(dir.File("study.db"));
  s->CreateParticipant({"P01", 70.0, 1.7});
  try {
    s->CreateParticipant({"P01", 75.0, 1.8});
    FAIL() << "a second P01 was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'P01'"), std::string::npos) << what;
    EXPECT_NE(what.find("already in use"), std::string::npos) << what;
  }
  const auto participants = s->Participants();
  ASSERT_EQ(participants.size(), 1u);
  EXPECT_DOUBLE_EQ(participants[0].body_mass_kg, 70.0);  // the first one, unchanged
}

TEST(StorageRecordStore, AFileThatIsNotSqliteIsRefusedAndItsBytesAreUnchanged) {
  TempDir dir;
  const std::string db = dir.File("notes.db");
  const std::string garbage = "this is my thesis, not a database\n" + std::string(5000, 'x');
  WriteBytes(db, garbage);
  try {
    OpenAdapter(db);
    FAIL() << "a text file was opened as a database";
  } catch (const st::StorageError& e) {
    EXPECT_EQ(e.kind(), st::ErrorKind::kNotADatabase);
    EXPECT_NE(std::string(e.what()).find(db), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadBytes(db), garbage);
  EXPECT_FALSE(std::filesystem::exists(db + "-wal"));
}

TEST(StorageRecordStore, ASaveAfterAnotherConsoleSavedIsAConflictAndTheNextSaveBuildsOnIt) {
  TempDir dir;
  const std::string db = dir.File("study.db");
  auto s = OpenAdapter(db);
  s->CreateParticipant({"P01", 70.0, 1.7});
  s->SaveVersion("P01", MakeVersion(0, 1.3, "mine"));
  {
    st::Store other = st::Store::Open(db);
    st::SaveProfileRequest r;
    r.participant_code = "P01";
    r.params = controller::ParamSet::Defaults();
    r.based_on_version = 1;
    r.author = "bob";
    other.SaveProfile(r);
  }
  EXPECT_THROW(s->SaveVersion("P01", MakeVersion(1, 1.5, "stale")), st::ConflictError);
  EXPECT_EQ(s->SaveVersion("P01", MakeVersion(1, 1.5, "again")), 3);
  st::Store check = st::Store::Open(db);
  const auto v = check.ListProfiles("P01");
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[1].author, "bob");
  EXPECT_EQ(v[2].parent_version, 2);
  EXPECT_EQ(v[2].source, "console:from-v1");  // the console's own origin is kept
}

struct Rig : testing::ConsoleRig {
  explicit Rig(RecordStore& s) : ConsoleRig(s) {}
};

TEST(ConsoleWithDatabase, RecordsTheSessionAndAnApplyAsAProfileVersionInTheFile) {
  TempDir dir;
  const std::string db = dir.File("study.db");
  {
    auto store = OpenAdapter(db);
    Rig r(*store);
    EXPECT_EQ(r.app.model().participant.store_label, "SQLite database " + db);
    r.Do(in::CreateParticipant{"P07", 68.4, 1.71});
    in::StartSession start;
    start.kind = in::StartSession::Kind::kRefinement;
    r.Do(start);
    r.Run(0.2);
    r.Do(in::SetDraftParam{ParamId::kGaitKExtLeft, 1.6});
    r.Do(in::ApplyDraft{"pulls too little"});
    r.Run(0.3);
    ASSERT_EQ(r.app.model().params.apply.state, ui::ApplyStatus::State::kAccepted);
    r.Do(in::EndSession{});
    EXPECT_TRUE(r.app.model().participant.store_error.empty())
        << r.app.model().participant.store_error;
  }
  st::Store s = st::Store::Open(db);
  const auto p = s.GetParticipant("P07");
  EXPECT_DOUBLE_EQ(p.body_mass_kg, 68.4);
  EXPECT_EQ(p.active_version, 1);
  const auto profile = s.LoadProfile("P07");
  EXPECT_EQ(profile.meta.version, 1);
  EXPECT_EQ(profile.meta.feedback_note, "pulls too little");
  EXPECT_EQ(profile.meta.author, "clinician");
  EXPECT_DOUBLE_EQ(profile.params[ParamId::kGaitKExtLeft], 1.6);

  const auto sessions = s.ListSessions("P07");
  ASSERT_EQ(sessions.size(), 1u);
  EXPECT_EQ(sessions[0].kind, st::SessionKind::kRefinement);
  EXPECT_FALSE(sessions[0].device_id.empty());
  EXPECT_TRUE(sessions[0].ended_us.has_value());
  const auto events = s.ListEvents(sessions[0].id);
  const auto* apply = FindEvent<st::ParamApply>(events);
  ASSERT_NE(apply, nullptr);
  ASSERT_EQ(apply->changes.size(), 1u);
  EXPECT_EQ(apply->changes[0].name, "gait.k_ext.left");
  EXPECT_DOUBLE_EQ(apply->changes[0].new_value, 1.6);
  const auto* ack = FindEvent<st::ParamAck>(events);
  ASSERT_NE(ack, nullptr);
  EXPECT_EQ(ack->request_id, apply->request_id);
  EXPECT_EQ(ack->result, st::AckResult::kAccepted);
  const auto* fb = FindEvent<st::FeedbackNote>(events);
  ASSERT_NE(fb, nullptr);
  EXPECT_EQ(fb->text, "pulls too little");
}

TEST(ConsoleWithDatabase, ExportWritesTheSessionAsCsvNextToTheDatabase) {
  TempDir dir;
  const std::string db = dir.File("study.db");
  auto store = OpenAdapter(db);
  Rig r(*store);
  r.Do(in::CreateParticipant{"P08", 70.0, 1.7});
  r.Do(in::StartSession{});
  r.Do(in::SetLoaTarget{0.2, 0.05});
  r.Run(0.1);
  r.Do(in::EndSession{});
  r.Do(in::ExportSession{});
  const auto sessions = store->store().ListSessions("P08");
  ASSERT_EQ(sessions.size(), 1u);
  const auto events_csv =
      dir.path() / "exports" / ("session-" + std::to_string(sessions[0].id) + "-events.csv");
  ASSERT_TRUE(std::filesystem::exists(events_csv)) << events_csv;
  EXPECT_NE(ReadBytes(events_csv.string()).find("loa_change"), std::string::npos);
  EXPECT_NE(r.app.model().log.back().text.find("exported"), std::string::npos);
}

TEST(ConsoleWithDatabase, APastSessionIsReviewedFromTheFileAndExportedByItsId) {
  TempDir dir;
  const std::string db = dir.File("study.db");
  {
    auto store = OpenAdapter(db);
    Rig r(*store);
    r.Do(in::CreateParticipant{"P10", 70.0, 1.7});
    r.Do(in::StartSession{});
    r.Do(in::AddNote{"first visit"});
    r.Run(0.1);
    r.Do(in::EndSession{});
  }
  // A later run of the console: the past session is there to review and export.
  auto store = OpenAdapter(db);
  Rig r(*store);
  r.Do(in::SelectParticipant{"P10"});
  r.Do(in::StartSession{});
  r.Do(in::AddNote{"second visit"});
  r.Run(0.1);
  const auto& rv = r.app.model().review;
  ASSERT_EQ(rv.sessions.size(), 2u);
  EXPECT_GT(rv.sessions[0].id, rv.sessions[1].id) << "newest first";
  const int first = rv.sessions[1].id;
  r.Do(in::ReviewSession{first});
  EXPECT_EQ(rv.selected, first);
  bool saw_first = false, saw_second = false;
  for (const auto& e : rv.events) {
    saw_first |= e.text.find("first visit") != std::string::npos;
    saw_second |= e.text.find("second visit") != std::string::npos;
  }
  EXPECT_TRUE(saw_first);
  EXPECT_FALSE(saw_second) << "only the reviewed session's events";
  r.Do(in::ExportSession{first});
  const auto csv = dir.path() / "exports" / ("session-" + std::to_string(first) + "-events.csv");
  ASSERT_TRUE(std::filesystem::exists(csv)) << csv;
  EXPECT_NE(ReadBytes(csv.string()).find("first visit"), std::string::npos);
  r.Do(in::ReviewSession{0});
  EXPECT_TRUE(rv.events.empty());
}

TEST(ConsoleWithDatabase, SelectingAParticipantLoadsTheActiveVersionNotTheNewest) {
  TempDir dir;
  const std::string db = dir.File("study.db");
  auto store = OpenAdapter(db);
  store->CreateParticipant({"P11", 70.0, 1.7});
  VersionRecord v;
  v.params = controller::ParamSet::Defaults();
  v.params[controller::ParamId::kGaitKExtLeft] = 1.1;
  v.params[controller::ParamId::kGaitKExtRight] = 1.1;
  ASSERT_EQ(store->SaveVersion("P11", v), 1);
  v.parent = 1;
  v.params[controller::ParamId::kGaitKExtLeft] = 2.2;
  v.params[controller::ParamId::kGaitKExtRight] = 2.2;
  ASSERT_EQ(store->SaveVersion("P11", v), 2);
  // The study coordinator made v1 active again (exotune db / storage library).
  store->store().SetActiveVersion("P11", 1);
  Rig r(*store);
  r.Do(in::SelectParticipant{"P11"});
  EXPECT_DOUBLE_EQ(r.app.model().params.draft[controller::ParamId::kGaitKExtLeft], 1.1);
}

TEST(ConsoleWithDatabase, TheMemoryFallbackSaysItIsNotSavedAndWhy) {
  MemoryStore store("Database not used: /x/study.db is not a database");
  Rig r(store);
  const auto& part = r.app.model().participant;
  EXPECT_EQ(part.store_label, "in memory: not saved");
  EXPECT_EQ(part.store_error,
            "In memory: not saved. Database not used: /x/study.db is not a database");
  r.Do(in::CreateParticipant{"P09", 70.0, 1.7});
  r.Do(in::StartSession{});
  r.Do(in::EndSession{});
  r.Do(in::ExportSession{});
  EXPECT_NE(r.app.model().log.back().text.find("Export failed"), std::string::npos);
}

}  // namespace
}  // namespace exotune::console
