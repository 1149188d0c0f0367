// Every panel drawn headless (no GL) in known states, and what pressing them asks for.
// Debian builds ImGui with asserts on: an IM_ASSERT in any view aborts the test.
#include <gtest/gtest.h>

#include <cmath>
#include <exotune/ui/views.hpp>

#include "headless.hpp"

namespace exotune::ui {
namespace {

using controller::ParamId;

ConsoleModel MakeWalkingModel(double seconds) {
  ConsoleModel m;
  m.device.discovered = {{"sim-local", "exo-sim", true}};
  m.device.selected_id = "sim-local";
  m.device.state = DeviceState::kAssisting;
  m.device.simulated = true;
  m.device.source_label = "LOCAL SIMULATION";
  m.assistance.running = true;
  m.assistance.loa = 0.2;
  m.assistance.loa_target = 0.3;
  for (int i = 0; i < static_cast<int>(seconds * 250); ++i) {
    TelemetrySample s;
    s.t_s = i / 250.0;
    const double ph = std::fmod(s.t_s, 1.1) / 1.1;
    s[Channel::kHipLeft] = static_cast<float>(0.4 * std::sin(2 * M_PI * ph));
    s[Channel::kHipRight] = static_cast<float>(-0.4 * std::sin(2 * M_PI * ph));
    s[Channel::kTauCmdLeft] = static_cast<float>(-6 * std::sin(2 * M_PI * ph));
    s[Channel::kTauCmdRight] = static_cast<float>(6 * std::sin(2 * M_PI * ph));
    s[Channel::kLoa] = 0.2f;
    s.heel_strike[0] = i % 275 == 0;
    s.heel_strike[1] = i % 275 == 137;
    m.AddTelemetry(s);
  }
  m.preview.activities.resize(2);
  for (auto& a : m.preview.activities) {
    a.label = "Walk";
    for (int k = 0; k < 101; ++k) {
      a.phase.push_back(static_cast<float>(k / 100.0));
      a.bio_torque.push_back(static_cast<float>(std::sin(k / 16.0)));
      a.bio_power.push_back(0.5f);
      a.exo_torque_applied.push_back(0.2f);
      a.exo_power_applied.push_back(0.1f);
      a.exo_torque_draft.push_back(0.3f);
      a.exo_power_draft.push_back(0.2f);
    }
  }
  return m;
}

TEST(Views, EveryPanelDrawsInEveryDeviceStateWithoutAnAssert) {
  test::Headless ui;
  ViewState vs;
  for (auto state : {DeviceState::kDisconnected, DeviceState::kIdle, DeviceState::kAssisting,
                     DeviceState::kFault, DeviceState::kEstop}) {
    ConsoleModel m = MakeWalkingModel(state == DeviceState::kAssisting ? 30 : 0);
    m.device.state = state;
    if (state == DeviceState::kFault) m.device.fault = controller::Fault::kImuStaleLeft;
    m.params.draft[ParamId::kGaitKExtLeft] = 2.0;
    m.preview.draft_differs = true;
    m.params.apply.state = ApplyStatus::State::kRejected;
    m.params.apply.message = "refused";
    for (int f = 0; f < 5; ++f) ui.Frame(m, vs);
  }
  vs.show_velocity = true;
  vs.traces_paused = true;
  ConsoleModel m = MakeWalkingModel(70);  // more than the ring buffer's window
  for (int f = 0; f < 5; ++f) ui.Frame(m, vs);
}

TEST(Views, EmptyModelDrawsWithoutAnAssert) {
  test::Headless ui;
  ViewState vs;
  ConsoleModel m;
  for (int f = 0; f < 3; ++f) ui.Frame(m, vs);
}

TEST(Views, PressingStopAsksForTheStop) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m = MakeWalkingModel(2);
  std::string err;
  const UiIntents out = ui.RunScript("wait 2\npress \"STOP\"\n", m, vs, &err);
  EXPECT_EQ(err, "");
  EXPECT_NE(out.Find<intent::EStop>(), nullptr);
}

TEST(Views, EscapeStopsEvenWhileTypingInAField) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m = MakeWalkingModel(2);
  std::string err;
  // Click into the feedback note (it keeps keyboard focus), then Esc.
  const UiIntents out =
      ui.RunScript("wait 2\npress \"Feedback note\"\nkey Escape\nwait 1\n", m, vs, &err);
  EXPECT_EQ(err, "");
  EXPECT_NE(out.Find<intent::EStop>(), nullptr);
}

TEST(Views, TypedParameterWithinBoundsEditsBothLockedSides) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m = MakeWalkingModel(2);
  std::string err;
  const UiIntents out =
      ui.RunScript("wait 2\ntype \"##gait.k_ext.left\" \"1.75\"\nwait 1\n", m, vs, &err);
  ASSERT_EQ(err, "");
  int left = 0, right = 0;
  for (const auto& i : out.items) {
    if (const auto* p = std::get_if<intent::SetDraftParam>(&i)) {
      EXPECT_DOUBLE_EQ(p->value, 1.75);
      left += p->id == ParamId::kGaitKExtLeft;
      right += p->id == ParamId::kGaitKExtRight;
    }
  }
  EXPECT_EQ(left, 1);
  EXPECT_EQ(right, 1);
}

TEST(Views, OutOfRangeTypedValueIsRefusedAtTheFieldWithTheBound) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m = MakeWalkingModel(2);
  std::string err;
  const UiIntents out =
      ui.RunScript("wait 2\ntype \"##gait.k_ext.left\" \"9\"\nwait 1\n", m, vs, &err);
  ASSERT_EQ(err, "");
  EXPECT_EQ(out.Find<intent::SetDraftParam>(), nullptr);
  const auto& f = vs.fields[static_cast<std::size_t>(ParamId::kGaitKExtLeft)];
  EXPECT_EQ(f.error, "refused: above maximum 5.00 N·m/kg/rad");
}

TEST(Views, NonFiniteTypedValueIsRefusedAtTheField) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m = MakeWalkingModel(2);
  std::string err;
  const UiIntents out =
      ui.RunScript("wait 2\ntype \"##gait.theta_ext_eq.left\" \"nan\"\nwait 1\n", m, vs, &err);
  ASSERT_EQ(err, "");
  EXPECT_EQ(out.Find<intent::SetDraftParam>(), nullptr);
  const auto& f = vs.fields[static_cast<std::size_t>(ParamId::kGaitThetaExtEqLeft)];
  EXPECT_EQ(f.error, "refused: not a finite number");
}

TEST(Views, AngleEntryIsInDegreesAndStoredInRadians) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m = MakeWalkingModel(2);
  std::string err;
  const UiIntents out =
      ui.RunScript("wait 2\ntype \"##gait.theta_ext_eq.left\" \"10\"\nwait 1\n", m, vs, &err);
  ASSERT_EQ(err, "");
  const auto* p = out.Find<intent::SetDraftParam>();
  ASSERT_NE(p, nullptr);
  EXPECT_NEAR(p->value, 10.0 / controller::kRadToDeg, 1e-12);
}

TEST(Views, ApplySendsTheFeedbackNoteWithTheDraft) {
  test::Headless ui;
  ViewState vs;
  ConsoleModel m = MakeWalkingModel(2);
  m.params.draft[ParamId::kGaitKFlexLeft] = 2.0;
  std::string err;
  const UiIntents out = ui.RunScript(
      "wait 2\ntype \"Feedback note\" \"too late on the stairs\"\npress \"Apply  Ctrl+Enter\"\n", m,
      vs, &err);
  ASSERT_EQ(err, "");
  const auto* a = out.Find<intent::ApplyDraft>();
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->note, "too late on the stairs");
}

TEST(Views, ShortcutsStartStopAndNudgeTheTarget) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m = MakeWalkingModel(2);
  std::string err;
  const UiIntents out = ui.RunScript("key F5\nkey F6\nkey Ctrl+Up\n", m, vs, &err);
  ASSERT_EQ(err, "");
  EXPECT_NE(out.Find<intent::StartAssistance>(), nullptr);
  EXPECT_NE(out.Find<intent::StopAssistance>(), nullptr);
  const auto* t = out.Find<intent::SetLoaTarget>();
  ASSERT_NE(t, nullptr);
  EXPECT_NEAR(t->target, 0.31, 1e-9);
}

TEST(Script, UnknownWidgetFailsNamingTheLine) {
  test::Headless ui;
  ViewState vs;
  const ConsoleModel m;
  std::string err;
  ui.RunScript("wait 1\npress \"No such button\"\n", m, vs, &err, 200);
  EXPECT_NE(err.find("script line 2"), std::string::npos) << err;
  EXPECT_NE(err.find("No such button"), std::string::npos) << err;
}

TEST(Script, SyntaxErrorsAreReportedAtLoad) {
  ScriptRunner r;
  std::string err;
  EXPECT_FALSE(r.Load("wait 1\nfrobnicate 3\n", &err));
  EXPECT_NE(err.find("line 2"), std::string::npos);
  EXPECT_FALSE(r.Load("wait_until loa_pct ~ 3\n", &err));
  EXPECT_FALSE(r.Load("press \"unterminated\n", &err));
}

TEST(ParamEntry, RefusesNonFiniteAndNonNumbers) {
  double v = 0;
  EXPECT_EQ(ParseParamEntry(ParamId::kGaitKExtLeft, "nan", &v), "refused: not a finite number");
  EXPECT_EQ(ParseParamEntry(ParamId::kGaitKExtLeft, "inf", &v), "refused: not a finite number");
  EXPECT_EQ(ParseParamEntry(ParamId::kGaitKExtLeft, "1e999", &v), "refused: not a finite number");
  EXPECT_EQ(ParseParamEntry(ParamId::kGaitKExtLeft, "", &v), "refused: not a number");
  EXPECT_EQ(ParseParamEntry(ParamId::kGaitKExtLeft, "1.2.3", &v), "refused: not a number");
  EXPECT_EQ(ParseParamEntry(ParamId::kGaitKExtLeft, "-0.5", &v),
            "refused: below minimum 0.00 N·m/kg/rad");
  EXPECT_EQ(ParseParamEntry(ParamId::kDescentLambda, "120", &v), "refused: above maximum 100 %");
  EXPECT_EQ(ParseParamEntry(ParamId::kDescentLambda, " 50 ", &v), "");
  EXPECT_DOUBLE_EQ(v, 0.5);
}

TEST(ParamTitle, IsTheNameInWordsWithoutTheSide) {
  EXPECT_EQ(ParamTitle(ParamId::kGaitKExtLeft), "Extension spring stiffness");
  EXPECT_EQ(ParamTitle(ParamId::kGaitThetaExtEqRight), "Extension spring equilibrium");
  EXPECT_EQ(ParamTitle(ParamId::kOutTorqueLimit), "Torque limit");
}

// Issue 4: the simulated biological moment is a trace only while the device sends the
// simulator's truth; a model fed by hardware (or the local simulation) never shows it.
bool HasPlot(const std::vector<TracePlotInfo>& plots, const std::string& id) {
  for (const auto& p : plots)
    if (p.id == id) return true;
  return false;
}

void AddSimTruth(ConsoleModel* m, double from_s, double seconds, bool truth) {
  for (int i = 0; i < static_cast<int>(seconds * 250); ++i) {
    TelemetrySample s;
    s.t_s = from_s + i / 250.0;
    const float v = static_cast<float>(std::sin(2 * M_PI * s.t_s));  // [rad/s]
    s[Channel::kVelLeft] = s[Channel::kVelRight] = v;
    if (truth) {
      s.sim_truth = true;
      s[Channel::kNormLeft] = s[Channel::kNormRight] = 10.0f * v;  // positive power only
      s[Channel::kBioLeft] = s[Channel::kBioRight] = 6.0f * v;     // the exo took 4 v
    }
    m->AddTelemetry(s);
  }
}

TEST(Traces, SimulatedMomentPlotOnlyWhileTheTelemetryCarriesTheTruth) {
  test::Headless ui;
  ViewState vs;
  ConsoleModel m = MakeWalkingModel(5);
  EXPECT_FALSE(m.device.sim_truth);
  EXPECT_FALSE(HasPlot(TracePlots(m, vs), "##simmoment"));
  EXPECT_EQ(TracePlots(m, vs).size(), 4u) << "angle, torque, power, context";

  AddSimTruth(&m, 5.0, 20.0, true);
  ASSERT_TRUE(m.device.sim_truth);
  const auto plots = TracePlots(m, vs);
  ASSERT_TRUE(HasPlot(plots, "##simmoment"));
  for (const auto& p : plots) {
    if (p.id == "##power") {
      // 6 v x v against 10 v x v: the biological positive work is 40 % less.
      EXPECT_NE(p.title.find("simulated bio W+ -40 %"), std::string::npos) << p.title;
    } else if (p.id == "##simmoment") {
      EXPECT_NE(p.title.find("Simulated"), std::string::npos) << p.title;
      ASSERT_EQ(p.labels.size(), 4u);
      EXPECT_NE(p.labels[2].find("bio"), std::string::npos);
      EXPECT_NE(p.labels[2].find("exo"), std::string::npos);
    }
  }
  for (int f = 0; f < 3; ++f) ui.Frame(m, vs);  // drawn without an assert

  AddSimTruth(&m, 25.0, 1.0, false);  // a device without truth (hardware) takes over
  EXPECT_FALSE(m.device.sim_truth);
  EXPECT_FALSE(HasPlot(TracePlots(m, vs), "##simmoment"));
  for (const auto& p : TracePlots(m, vs)) {
    if (p.id == "##power") {
      EXPECT_EQ(p.title, "Exo power [W]");
    }
  }
}

TEST(Traces, SimPositiveWorkIntegratesOnlyPositivePowerAndSkipsMissingTruth) {
  ConsoleModel m;
  AddSimTruth(&m, 0.0, 4.0, true);
  const SimPositiveWork w = ComputeSimPositiveWork(m.traces, 0.0, 4.0);
  // Two sides x 4 s x mean of 10 sin^2 = 5 W: 40 J normative, 24 J biological.
  EXPECT_NEAR(w.normative_J, 40.0, 0.2);
  EXPECT_NEAR(w.bio_J, 24.0, 0.2);
  EXPECT_NEAR(w.reduction(), 0.4, 1e-3);
  ConsoleModel none;
  AddSimTruth(&none, 0.0, 4.0, false);  // NaN moments: no work, no reduction
  const SimPositiveWork z = ComputeSimPositiveWork(none.traces, 0.0, 4.0);
  EXPECT_EQ(z.samples, 0u);
  EXPECT_TRUE(std::isnan(z.reduction()));
}

}  // namespace
}  // namespace exotune::ui
