// The simulated AK80-9 and the in-process virtual CAN bus: real MIT frames both ways.
#include "exotune/device/sim/sim_ak80.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/sim/virtual_can_bus.hpp"

namespace exotune::device::sim {
namespace {

using namespace std::chrono_literals;
constexpr double kDt_s = 0.001;

struct Rig {
  VirtualCanBus bus;
  VirtualCanBus::Endpoint* host = bus.Connect();
  VirtualCanBus::Endpoint* wire = bus.Connect();
  SimAk80 motor{wire, ak80::DefaultProfile(), SimAk80Config{}};

  void Send(const CanFrame& f) { ASSERT_TRUE(host->Send(f, Deadline::In(10ms)).ok()); }
  void Special(ak80::Special s) { Send(*ak80::EncodeSpecial(1, s)); }
  void Torque(double t_Nm) {
    Send(ak80::EncodeCommand(ak80::DefaultProfile(), 1, {0, 0, 0, 0, t_Nm}).frame);
  }
  // Steps the motor and returns the replies that came back.
  std::vector<ak80::MitReply> StepAndRead(int steps = 1) {
    std::vector<ak80::MitReply> out;
    for (int i = 0; i < steps; ++i) motor.Step(kDt_s);
    CanFrame f;
    while (host->Receive(&f, Deadline::Now()).ok()) {
      ak80::MitReply r;
      EXPECT_EQ(ak80::DecodeReply(ak80::DefaultProfile(), f, &r, 1), ak80::DecodeError::kNone);
      out.push_back(r);
    }
    return out;
  }
};

TEST(VirtualCanBus, DeliversToOthersButNotBackToTheSender) {
  VirtualCanBus bus;
  auto* a = bus.Connect();
  auto* b = bus.Connect();
  auto* c = bus.Connect();
  CanFrame f;
  f.id = 7;
  f.dlc = 1;
  ASSERT_TRUE(a->Send(f, Deadline::Now()).ok());
  CanFrame got;
  EXPECT_TRUE(b->Receive(&got, Deadline::Now()).ok());
  EXPECT_TRUE(c->Receive(&got, Deadline::Now()).ok());
  EXPECT_EQ(got, f);
  EXPECT_EQ(a->Receive(&got, Deadline::In(5ms)).code, StatusCode::kTimeout);
}

TEST(VirtualCanBus, InjectedLossAndInterfaceDown) {
  VirtualCanBus bus;
  auto* a = bus.Connect();
  auto* b = bus.Connect();
  CanFrame f;
  f.dlc = 1;
  a->DropNextSent(1);
  EXPECT_TRUE(a->Send(f, Deadline::Now()).ok());  // lost silently, as on a wire
  EXPECT_EQ(b->pending(), 0u);
  EXPECT_TRUE(a->Send(f, Deadline::Now()).ok());
  EXPECT_EQ(b->pending(), 1u);
  bus.SetDown(true);
  EXPECT_EQ(a->Send(f, Deadline::Now()).code, StatusCode::kInterfaceDown);
}

TEST(SimAk80, AnswersEveryFrameWithOneReply) {
  Rig rig;
  rig.Special(ak80::Special::kEnter);
  auto r = rig.StepAndRead();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].motor_id, 1);
  EXPECT_EQ(r[0].temperature_C, 25.0);
  EXPECT_EQ(r[0].error_code, 0);
  EXPECT_TRUE(rig.motor.motor_mode());
  rig.Torque(0);
  rig.Torque(0);
  EXPECT_EQ(rig.StepAndRead().size(), 2u);
  EXPECT_EQ(rig.StepAndRead().size(), 0u);  // MIT mode does not stream
}

TEST(SimAk80, TorqueFollowsTheCommandWithAFirstOrderLag) {
  Rig rig;
  rig.Special(ak80::Special::kEnter);
  rig.Torque(5.0);
  rig.StepAndRead(4);  // one lag constant (4 ms)
  EXPECT_NEAR(rig.motor.torque_Nm(), 5.0 * (1 - std::exp(-1.0)), 0.05);
  rig.StepAndRead(30);
  EXPECT_NEAR(rig.motor.torque_Nm(), 5.0, 0.01);
  rig.Torque(5.0);
  const auto r = rig.StepAndRead();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_NEAR(r[0].torque_Nm, 5.0, 36.0 / 4095 + 0.01);  // within one LSB of the field
  EXPECT_GT(rig.motor.velocity_rad_s(), 0.0);            // the joint accelerates
}

TEST(SimAk80, CommandsOutsideMotorModeAreAnsweredButIgnored) {
  Rig rig;
  rig.Torque(5.0);
  EXPECT_EQ(rig.StepAndRead(20).size(), 1u);
  EXPECT_EQ(rig.motor.torque_Nm(), 0.0);
}

TEST(SimAk80, TorqueSaturatesAtTheFieldLimit) {
  Rig rig;
  rig.Special(ak80::Special::kEnter);
  rig.Send(ak80::EncodeCommand(ak80::DefaultProfile(), 1, {12.0, 0, 500, 0, 18}).frame);
  rig.StepAndRead(50);
  EXPECT_LE(rig.motor.torque_Nm(), 18.0 + 1e-9);
  EXPECT_NEAR(rig.motor.torque_Nm(), 18.0, 0.01);
}

TEST(SimAk80, ExitMotorModeDropsTorqueToZero) {
  Rig rig;
  rig.Special(ak80::Special::kEnter);
  rig.Torque(8.0);
  rig.StepAndRead(30);
  rig.Special(ak80::Special::kExit);
  rig.StepAndRead(40);
  EXPECT_FALSE(rig.motor.motor_mode());
  EXPECT_NEAR(rig.motor.torque_Nm(), 0.0, 0.01);
}

TEST(SimAk80, SustainedTorqueHeatsItUntilTheOverTemperatureError) {
  Rig rig;
  rig.Special(ak80::Special::kEnter);
  rig.motor.external_torque_Nm = -18.0;  // held still by the wearer
  rig.Torque(18.0);
  double t_s = 0;
  while (rig.motor.error_code() == 0 && t_s < 600) {
    rig.motor.Step(0.01);
    t_s += 0.01;
  }
  EXPECT_EQ(rig.motor.error_code(), 1);
  EXPECT_GT(t_s, 30.0);  // minutes of thermal capacity, not milliseconds
  rig.StepAndRead(0);    // drop the replies to the frames before
  rig.Torque(18.0);
  const auto r = rig.StepAndRead(50);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].error_code, 1);
  EXPECT_GT(*r[0].temperature_C, 79.0);
  EXPECT_NEAR(rig.motor.torque_Nm(), 0.0, 0.01);  // it stops driving on error
}

TEST(SimAk80, ScriptedReplyLossAndErrorByte) {
  Rig rig;
  rig.motor.mute = true;
  rig.Special(ak80::Special::kEnter);
  EXPECT_TRUE(rig.StepAndRead().empty());
  rig.motor.mute = false;
  rig.motor.forced_error = 5;  // encoder
  rig.Torque(0);
  const auto r = rig.StepAndRead();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].error_code, 5);
}

TEST(SimAk80, SetZeroGoesQuietThenReportsZeroPosition) {
  Rig rig;
  rig.Special(ak80::Special::kEnter);
  rig.motor.external_torque_Nm = 1.0;
  rig.StepAndRead(200);
  rig.motor.external_torque_Nm = 0.0;
  ASSERT_GT(std::abs(rig.motor.position_rad()), 0.1);
  rig.Special(ak80::Special::kZero);
  EXPECT_EQ(rig.StepAndRead().size(), 1u);
  rig.Torque(0);
  EXPECT_TRUE(rig.StepAndRead().empty());  // quiet while zeroing
  rig.StepAndRead(600);
  rig.Torque(0);
  const auto r = rig.StepAndRead();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_NEAR(r[0].position_rad, rig.motor.position_rad(), 0.001);
}

}  // namespace
}  // namespace exotune::device::sim
