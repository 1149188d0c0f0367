// The console's composition root without a window: the local simulation stands in for
// the device, the memory store for storage; intents go in, the model and records come out.
#include <gtest/gtest.h>

#include <exotune/io/normative_csv.hpp>

#include "console_app.hpp"
#include "console_rig.hpp"
#include "local_sim_source.hpp"
#include "record_store.hpp"

namespace exotune::console {
namespace {

using controller::ParamId;
namespace in = ui::intent;

using testing::ConsoleRig;
using testing::kFrame_s;
using testing::Normative;

// The rig with the memory store (events read back from it).
struct MemoryHolder {
  MemoryStore memory;
};
struct Rig : MemoryHolder, ConsoleRig {
  Rig() : ConsoleRig(memory) {}
  MemoryStore& store = memory;
};

TEST(Console, ConnectsToTheOnlyDeviceAndLabelsItASimulation) {
  Rig r;
  r.Run(0.1);
  EXPECT_EQ(r.app.model().device.state, ui::DeviceState::kIdle);
  EXPECT_TRUE(r.app.model().device.simulated);
  EXPECT_EQ(r.app.model().device.source_label, "LOCAL SIMULATION");
  EXPECT_GT(r.app.model().traces.size(), 20u);
}

TEST(Console, LoaRampsNoFasterThanRequested) {
  Rig r;
  r.Do(in::StartAssistance{});
  r.Run(0.1);
  r.Do(in::SetLoaTarget{0.3, 0.02});
  r.Run(5.0);
  EXPECT_NEAR(r.Q("loa_pct"), 10.0, 0.6);  // 5 s at 2 %/s
  r.Run(15.0);
  EXPECT_NEAR(r.Q("loa_pct"), 30.0, 1e-6);
}

TEST(Console, ApplyBecomesAVersionWithItsNoteAndRevertRestoresIt) {
  Rig r;
  r.Do(in::CreateParticipant{"P01", 70.0, 1.7});
  r.Do(in::StartSession{});
  r.Run(0.2);
  r.Do(in::SetDraftParam{ParamId::kGaitKExtLeft, 1.6});
  r.Do(in::ApplyDraft{"pulls too little"});
  EXPECT_EQ(r.app.model().params.apply.state, ui::ApplyStatus::State::kPending);
  r.Run(0.2);
  EXPECT_EQ(r.app.model().params.apply.state, ui::ApplyStatus::State::kAccepted);
  EXPECT_EQ(r.Q("applied_version"), 1);
  EXPECT_DOUBLE_EQ(r.Q("applied.gait.k_ext.left"), 1.6);
  r.Do(in::SetDraftParam{ParamId::kGaitKExtLeft, 2.0});
  r.Do(in::ApplyDraft{"too much now"});
  r.Run(0.2);
  EXPECT_EQ(r.Q("applied_version"), 2);
  r.Do(in::RevertToVersion{1});
  r.Run(0.2);
  EXPECT_DOUBLE_EQ(r.Q("applied.gait.k_ext.left"), 1.6);
  const auto versions = r.store.Versions("P01");
  ASSERT_EQ(versions.size(), 3u);
  EXPECT_EQ(versions[0].note, "pulls too little");
  EXPECT_EQ(versions[1].parent, 1);
  EXPECT_EQ(versions[2].note, "revert to v1");
  EXPECT_EQ(r.Q("draft_changes"), 0);
}

TEST(Console, ANonLiveChangeWhileAssistingIsRefusedAndTheDraftKept) {
  Rig r;
  r.Do(in::StartAssistance{});
  r.Run(0.2);
  r.Do(in::SetDraftParam{ParamId::kOutTorqueCutoff, 8.0});
  r.Do(in::ApplyDraft{""});
  r.Run(0.2);
  const auto& p = r.app.model().params;
  EXPECT_EQ(p.apply.state, ui::ApplyStatus::State::kRejected);
  EXPECT_EQ(p.apply.message, "output.torque_cutoff can change only while assistance is stopped");
  EXPECT_DOUBLE_EQ(p.draft[ParamId::kOutTorqueCutoff], 8.0);
  EXPECT_DOUBLE_EQ(p.applied[ParamId::kOutTorqueCutoff], 5.0);
}

TEST(Console, StopLatchesUntilClearedAndAssistanceRestartsFromZero) {
  Rig r;
  r.Do(in::StartAssistance{});
  r.Run(0.1);
  r.Do(in::SetLoaTarget{0.2, 0.1});
  r.Run(3.0);
  r.Do(in::EStop{});
  r.Run(0.5);
  EXPECT_EQ(r.app.model().device.state, ui::DeviceState::kEstop);
  EXPECT_NEAR(r.app.model().traces.value(ui::Channel::kTauCmdLeft, r.app.model().traces.size() - 1),
              0.0, 1e-9);
  r.Do(in::ClearFault{});
  r.Run(0.2);
  EXPECT_EQ(r.app.model().device.state, ui::DeviceState::kIdle);
  EXPECT_EQ(r.Q("loa_pct"), 0.0);
}

TEST(Console, AutoRampHoldsWhenThePeakExtensionTorqueReachesTheTarget) {
  Rig r;
  r.Run(2.0);  // walking
  r.Do(in::StartAutoRamp{8.0, 0.05});
  r.Run(30.0);
  EXPECT_EQ(r.app.model().assistance.auto_ramp, ui::AssistanceView::AutoRamp::kHolding);
  const double held = r.Q("loa_pct");
  EXPECT_GT(held, 5.0);
  EXPECT_LT(held, 60.0);
  r.Run(5.0);
  EXPECT_DOUBLE_EQ(r.Q("loa_pct"), held);
  // Held near the target: not far past it (one stride's worth of ramp at most).
  EXPECT_GE(r.Q("peak_ext_Nm"), 8.0);
  EXPECT_LT(r.Q("peak_ext_Nm"), 8.0 * 1.35);
}

TEST(AutoRamp, PausesWhenNoStridesAreSeenAndResumesWhenTheyAre) {
  AutoRamp a;
  a.Start(22.0, 0.02, 0.0);
  auto r1 = a.Update(0.0, 0.0, 0.0, 0.0);
  ASSERT_TRUE(r1);
  EXPECT_DOUBLE_EQ(r1->target, 1.0);  // ramp up, rate-limited by the device
  auto r2 = a.Update(5.0, 0.1, 3.0, AutoRamp::kStrideGap_s + 1);
  ASSERT_TRUE(r2);
  EXPECT_DOUBLE_EQ(r2->target, 0.1);  // hold where it is
  EXPECT_FALSE(a.Update(6.0, 0.1, 3.0, AutoRamp::kStrideGap_s + 2));
  auto r3 = a.Update(7.0, 0.1, 3.0, 0.5);
  ASSERT_TRUE(r3);
  EXPECT_DOUBLE_EQ(r3->target, 1.0);
  auto r4 = a.Update(8.0, 0.5, 22.5, 0.5);
  ASSERT_TRUE(r4);
  EXPECT_DOUBLE_EQ(r4->target, 0.5);
  EXPECT_EQ(a.phase(), ui::AssistanceView::AutoRamp::kHolding);
}

TEST(Console, ThePreviewShowsDraftAgainstAppliedWithSim) {
  Rig r;
  r.Run(0.1);
  const auto& pv = r.app.model().preview;
  ASSERT_GE(pv.activities.size(), 5u);
  EXPECT_FALSE(pv.draft_differs);
  const double before = pv.activities[0].sim_power_applied;
  r.Do(in::SetDraftParam{ParamId::kGaitKExtLeft, 3.0});
  r.Do(in::SetDraftParam{ParamId::kGaitKExtRight, 3.0});
  r.Run(0.05);
  EXPECT_TRUE(pv.draft_differs);
  EXPECT_DOUBLE_EQ(pv.activities[0].sim_power_applied, before);
  EXPECT_GT(pv.activities[0].peak_ext_draft_Nm, pv.activities[0].peak_ext_applied_Nm);
}

TEST(Console, EveryChangeIsAnEventOfTheSession) {
  Rig r;
  r.Do(in::CreateParticipant{"P02", 80.0, 1.8});
  r.Do(in::StartSession{});
  r.Do(in::StartAssistance{});
  r.Do(in::SetLoaTarget{0.1, 0.05});
  r.Do(in::AddNote{"feels fine"});
  r.Do(in::EStop{});
  r.Run(0.3);
  r.Do(in::EndSession{});
  const auto events = r.store.Events(1);
  std::vector<std::string> kinds;
  for (const auto& e : events) kinds.push_back(e.kind);
  // The press is the e-stop (from the console); the device latching it is its
  // confirmation, recorded as the fault it latched: one stop, one e-stop event.
  const std::vector<std::string> expected = {"session", "loa",   "loa",    "note",
                                             "estop",   "fault", "session"};
  EXPECT_EQ(kinds, expected);
}

TEST(Console, AStopNobodyHerePressedIsAnEStopFromTheDevice) {
  Rig r;
  r.Do(in::CreateParticipant{"P03", 80.0, 1.8});
  r.Do(in::StartSession{});
  r.Do(in::StartAssistance{});
  r.Run(0.2);
  r.Do(in::InjectSimFault{controller::Fault::kEstop});  // the device's own stop button
  r.Run(0.3);
  const auto events = r.store.Events(1);
  int estops = 0;
  for (const auto& e : events)
    if (e.kind == "estop") {
      ++estops;
      EXPECT_NE(e.text.find("at the device"), std::string::npos) << e.text;
    }
  EXPECT_EQ(estops, 1);
}

}  // namespace
}  // namespace exotune::console
