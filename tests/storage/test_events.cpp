// The event vocabulary: every kind survives the database, in order; unknown kinds and
// malformed data are refused; fields added later read as defaults from old rows.
#include <gtest/gtest.h>

#include <exotune/storage/store.hpp>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using testing::MakeParticipant;
using testing::TempDir;
using testing::TestOptions;

std::vector<Event> OneOfEach() {
  std::vector<Event> ev;
  std::int64_t t = 1'740'787'200'000'000;
  auto add = [&](EventData d) { ev.push_back({t += 250'000, std::move(d)}); };
  add(LoaChange{0.5, 0.2, 0.5, 0.1, true, false});
  add(ParamApply{7, 3, {{"gait.k_ext.left", 1.2, 1.5}, {"gait.phi_ext", 0.0, -0.5}}});
  add(ParamAck{7, AckResult::kRejected, 3, "gait.k_ext.left above maximum", 0.012});
  add(FeedbackNote{"pulls too hard in extension on the stairs", 3});
  add(MakeFaultEvent(controller::Fault::kImuStaleLeft));
  add(FaultCleared{33, "alice"});
  add(Estop{EstopSource::kButton});
  add(ConnectionLost{"exo-01"});
  add(ConnectionRestored{"exo-01", 2.5});
  add(OperatorNote{"participant rests"});
  return ev;
}

TEST(Events, EveryKindRoundTripsThroughTheDatabaseInOrder) {
  TempDir dir;
  auto store = Store::Open(dir.File("e.db"), TestOptions());
  store.AddParticipant(MakeParticipant("P01"));
  const auto s = store.StartSession({"P01", SessionKind::kRefinement, "exo-01", "test", {}, {}});
  const auto in = OneOfEach();
  for (const auto& e : in) store.AddEvent(s.id, e);
  const auto out = store.ListEvents(s.id);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].event.t_us, in[i].t_us);
    EXPECT_EQ(KindName(out[i].event.data), KindName(in[i].data));
    EXPECT_EQ(EventDataToJson(out[i].event.data), EventDataToJson(in[i].data)) << i;
  }
  const auto& ack = std::get<ParamAck>(out[2].event.data);
  EXPECT_EQ(ack.result, AckResult::kRejected);
  EXPECT_EQ(ack.reason_code, 3);
  const auto& fault = std::get<FaultEvent>(out[4].event.data);
  EXPECT_EQ(fault.code, 33);
  EXPECT_EQ(fault.text, "left thigh IMU stale");
  EXPECT_TRUE(fault.latched);
  EXPECT_EQ(std::get<ParamApply>(out[1].event.data).changes.at(1).new_value, -0.5);
  EXPECT_EQ(store.GetSession(s.id).event_count, static_cast<int>(in.size()));
}

TEST(Events, KindNamesAreTheStableStringsOfTheSchema) {
  const std::vector<std::string> expected = {
      "loa_change", "param_apply",     "param_ack",           "feedback", "fault", "fault_cleared",
      "estop",      "connection_lost", "connection_restored", "note"};
  const auto ev = OneOfEach();
  ASSERT_EQ(ev.size(), expected.size());
  for (std::size_t i = 0; i < ev.size(); ++i) EXPECT_EQ(KindName(ev[i].data), expected[i]);
}

TEST(Events, DescriptionsAreInWords) {
  EXPECT_EQ(Describe(LoaChange{0.5, 0.2, 0.5, 0.1, true, false}),
            "LoA target 0.50 at 0.100/s (asked 0.50 at 0.200/s, clamped)");
  EXPECT_EQ(Describe(MakeFaultEvent(controller::Fault::kEstop)),
            "fault 37: emergency stop (latched)");
  EXPECT_EQ(Describe(ConnectionRestored{"exo-01", 2.5}),
            "connection to exo-01 restored after 2.5 s");
}

TEST(Events, UnknownKindAndMalformedDataAreRefused) {
  EXPECT_THROW(EventDataFromJson("teleport", "{}"), StorageError);
  EXPECT_THROW(EventDataFromJson("fault", "not json"), StorageError);
  EXPECT_THROW(EventDataFromJson("fault", "[1,2]"), StorageError);
  EXPECT_THROW(EventDataFromJson("fault", R"({"code": "x"})"), StorageError);
}

TEST(Events, FieldsAbsentFromOldRowsReadAsDefaults) {
  const auto e = EventDataFromJson("param_ack", R"({"request_id": 4})");
  const auto& ack = std::get<ParamAck>(e);
  EXPECT_EQ(ack.request_id, 4u);
  EXPECT_EQ(ack.result, AckResult::kAccepted);
  EXPECT_EQ(ack.reason, "");
}

TEST(Events, AnEventForAMissingSessionIsRefusedAndNothingIsWritten) {
  TempDir dir;
  auto store = Store::Open(dir.File("e.db"), TestOptions());
  try {
    store.AddEvent(99, {1, OperatorNote{"x"}});
    FAIL() << "expected a refusal";
  } catch (const StorageError& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kNotFound);
  }
  EXPECT_EQ(testing::RawInt(store.handle(), "SELECT count(*) FROM events"), 0);
}

TEST(Events, ABatchIsAllOrNothing) {
  TempDir dir;
  auto store = Store::Open(dir.File("e.db"), TestOptions());
  store.AddParticipant(MakeParticipant("P01"));
  const auto s = store.StartSession({"P01", SessionKind::kAcclimation, "exo-01", "test", {}, {}});
  // A trigger makes the third insert fail, as a full disk would.
  sqlite3_exec(store.handle(),
               "CREATE TEMP TRIGGER fail_third BEFORE INSERT ON events "
               "WHEN (SELECT count(*) FROM events) >= 2 BEGIN SELECT RAISE(ABORT, 'boom'); END;",
               nullptr, nullptr, nullptr);
  const auto ev = OneOfEach();
  EXPECT_THROW(store.AddEvents(s.id, ev), StorageError);
  EXPECT_EQ(store.ListEvents(s.id).size(), 0u);
}

}  // namespace
}  // namespace exotune::storage
