// The console's device source over the real link (issue 7): ConsoleApp with a
// LinkDeviceSource, against the daemon (`exotune-controller --sim`) in a separate
// process (secured DDS, loopback). What a clinician meets when the device is healthy, and when it
// vanishes in the middle of an apply.
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "console_app.hpp"
#include "link_device_source.hpp"
#include "link_test_util.hpp"
#include "record_store.hpp"

namespace {

using namespace exotune;
using exotune::link::test::Proc;
using exotune::link::test::Secured;
using std::chrono::milliseconds;
namespace in = ui::intent;

struct Rig {
  explicit Rig(int domain, const std::string& id)
      : device(std::make_unique<Proc>(link::test::DeviceArgs(domain, id))) {
    EXPECT_EQ(link::test::WaitReady(*device), "ready") << device->Stderr();
    console::LinkDeviceSource::Options o;
    o.client.link = Secured(domain, "console");
    source = std::make_unique<console::LinkDeviceSource>(o);
    found = source->WaitForDevice(id, milliseconds(10000));
    app = std::make_unique<console::ConsoleApp>(*source, store, normative);
    t0 = std::chrono::steady_clock::now();
  }
  double Now() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  // Frames at about 60 Hz of real time, as the console runs them.
  void Run(double seconds) {
    const double until = Now() + seconds;
    while (Now() < until) {
      app->Update(Now());
      std::this_thread::sleep_for(milliseconds(16));
    }
  }
  template <class F>
  bool RunUntil(F pred, double timeout_s) {
    const double until = Now() + timeout_s;
    while (Now() < until) {
      app->Update(Now());
      if (pred()) return true;
      std::this_thread::sleep_for(milliseconds(16));
    }
    return false;
  }
  void Do(const ui::Intent& i) {
    ui::UiIntents x;
    x.items.push_back(i);
    app->Execute(x);
  }
  std::unique_ptr<Proc> device;
  std::unique_ptr<console::LinkDeviceSource> source;
  console::MemoryStore store;
  std::vector<controller::NormativeActivity> normative;
  std::unique_ptr<console::ConsoleApp> app;
  std::chrono::steady_clock::time_point t0;
  bool found = false;
};

TEST(ConsoleOverLink, ConnectsSeesTelemetryAndStartsAssistance) {
  Rig r(172, "exo-c1");
  ASSERT_TRUE(r.found);
  const auto& m = r.app->model();
  EXPECT_EQ(m.device.selected_id, "exo-c1") << "the one device on offer is connected";
  EXPECT_NE(m.device.source_label.find("over the DDS link"), std::string::npos)
      << m.device.source_label;
  ASSERT_TRUE(r.RunUntil([&] { return m.traces.size() > 100; }, 5.0)) << "telemetry flows";
  EXPECT_EQ(m.device.state, ui::DeviceState::kIdle);
  EXPECT_TRUE(r.RunUntil([&] { return m.device.loop_hz > 200.0; }, 4.0))
      << "loop rate from the status: " << m.device.loop_hz;
  r.Do(in::StartAssistance{});
  r.Do(in::SetLoaTarget{0.2, 0.1});
  EXPECT_TRUE(r.RunUntil([&] { return m.device.state == ui::DeviceState::kAssisting; }, 3.0));
  EXPECT_TRUE(r.RunUntil([&] { return m.assistance.loa >= 0.1; }, 5.0))
      << "the device ramps: LoA " << m.assistance.loa;
}

TEST(ConsoleOverLink, ADeviceThatVanishesMidApplyLeavesTheDraftAndSaysSo) {
  Rig r(173, "exo-c2");
  ASSERT_TRUE(r.found);
  const auto& m = r.app->model();
  ASSERT_TRUE(r.RunUntil([&] { return m.device.state == ui::DeviceState::kIdle; }, 5.0));
  const double before = m.params.applied[controller::ParamId::kGaitKExtLeft];
  r.Do(in::SetDraftParam{controller::ParamId::kGaitKExtLeft, before + 0.3});
  r.Run(0.1);
  // The device freezes (a crash, a cable): it answers nothing from now on.
  ::kill(r.device->pid(), SIGSTOP);
  r.Do(in::ApplyDraft{"stronger extension"});
  const bool answered = r.RunUntil(
      [&] {
        const auto s = m.params.apply.state;
        return s == ui::ApplyStatus::State::kRejected || s == ui::ApplyStatus::State::kLost;
      },
      6.0);
  ::kill(r.device->pid(), SIGKILL);
  ASSERT_TRUE(answered) << "the console says the apply did not happen";
  const std::string& why = m.params.apply.message;
  EXPECT_TRUE(why.find("lost") != std::string::npos || why.find("no answer") != std::string::npos)
      << why;
  EXPECT_DOUBLE_EQ(m.params.draft[controller::ParamId::kGaitKExtLeft], before + 0.3)
      << "the draft is kept";
  EXPECT_DOUBLE_EQ(m.params.applied[controller::ParamId::kGaitKExtLeft], before);
  EXPECT_TRUE(m.participant.versions.empty()) << "nothing was saved as applied";
  EXPECT_TRUE(r.RunUntil([&] { return m.device.state == ui::DeviceState::kDisconnected; }, 3.0))
      << "the device shows as lost";
}

// Two consoles on one device: while another console controls it, this one says so in its
// device bar, its Start is refused with the reason in the log, and its STOP still acts.
// Once the other console is gone, this one's next command takes control.
TEST(ConsoleOverLink, WhileAnotherConsoleControlsTheDeviceOnlyStopActsFromHere) {
  Rig r(171, "exo-c4");
  ASSERT_TRUE(r.found);
  const auto& m = r.app->model();
  ASSERT_TRUE(r.RunUntil([&] { return m.device.state == ui::DeviceState::kIdle; }, 5.0));
  EXPECT_EQ(r.app->Query("controlled_elsewhere"), 0.0);
  auto other = std::make_unique<link::LinkClient>([] {
    link::ClientOptions o;
    o.link = Secured(171, "console");
    o.command_timeout = milliseconds(5000);
    return o;
  }());
  ASSERT_TRUE(other->WaitFor(
      "exo-c4", [](const link::DeviceInfo& d) { return d.alive; }, milliseconds(10000)));
  ASSERT_TRUE(other->Start("exo-c4").accepted());
  ASSERT_TRUE(r.RunUntil([&] { return !m.device.controlled_by.empty(); }, 5.0));
  EXPECT_EQ(m.device.controlled_by, other->console_id());
  EXPECT_EQ(r.app->Query("controlled_elsewhere"), 1.0);
  auto logged = [&](const std::string& what) {
    for (const auto& e : m.log)
      if (e.text.find(what) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(logged("controlled by another console (" + other->console_id()));

  // This console's level change is refused, with why; its STOP is taken.
  r.Do(in::SetLoaTarget{0.3, 0.1});
  EXPECT_TRUE(
      r.RunUntil([&] { return logged("the device is controlled by " + other->console_id()); }, 5.0))
      << "the refusal and its reason are in the log";
  r.Do(in::EStop{});
  EXPECT_TRUE(r.RunUntil([&] { return m.device.state == ui::DeviceState::kEstop; }, 5.0))
      << "STOP acts from any console";

  // The other console closes: control is free, and this console's clear takes it.
  other.reset();
  ASSERT_TRUE(r.RunUntil([&] { return m.device.controlled_by.empty(); }, 5.0));
  EXPECT_EQ(r.app->Query("controlled_elsewhere"), 0.0);
  r.Do(in::ClearFault{});
  EXPECT_TRUE(r.RunUntil([&] { return m.device.state == ui::DeviceState::kIdle; }, 5.0))
      << "this console controls the device now";
}

// Issue 4: the daemon's simulator sends its truth, and the console shows the biological
// moment (normative - exo) as a simulated trace with the positive work it saves.
TEST(ConsoleOverLink, SimulatedDaemonsBiologicalMomentReachesTheTraces) {
  Rig r(174, "exo-c3");
  ASSERT_TRUE(r.found);
  const auto& m = r.app->model();
  ASSERT_TRUE(r.RunUntil([&] { return m.device.state == ui::DeviceState::kIdle; }, 5.0));
  // The telemetry reader can match after the status one: wait for the first samples.
  EXPECT_TRUE(r.RunUntil([&] { return m.device.sim_truth; }, 5.0)) << "the daemon runs --sim";
  r.Do(in::StartAssistance{});
  r.Do(in::SetLoaTarget{0.5, 1.0});
  // Walking (after the scenario's 5 s of standing) at a level: the two moments part.
  float parted_Nm = 0.0f;
  const bool parted = r.RunUntil(
      [&] {
        const std::size_t n = m.traces.size();
        for (std::size_t i = n > 250 ? n - 250 : 0; i < n; ++i) {
          const float norm = m.traces.value(ui::Channel::kNormLeft, i);
          const float bio = m.traces.value(ui::Channel::kBioLeft, i);
          if (std::isfinite(norm) && std::isfinite(bio))
            parted_Nm = std::max(parted_Nm, std::fabs(norm - bio));
        }
        return parted_Nm > 3.0f;
      },
      20.0);
  EXPECT_TRUE(parted) << "normative and biological differ by the exo torque: " << parted_Nm;
  ASSERT_TRUE(m.device.sim_truth);
  bool shown = false;
  for (const auto& p : ui::TracePlots(m, ui::ViewState{}))
    if (p.id == "##simmoment") shown = p.title.find("Simulated") != std::string::npos;
  EXPECT_TRUE(shown) << "the traces show the simulated hip moment";
}

}  // namespace
