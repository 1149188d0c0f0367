// The device drivers the loop uses: the AK80-9 lifecycle on one bus and the GX5's
// sample assembly and geometry.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <cmath>
#include <mutex>
#include <vector>

#include "exotune/device/ak80_actuator.hpp"
#include "exotune/device/imu_driver.hpp"
#include "exotune/device/sim/sim_ak80.hpp"
#include "exotune/device/sim/sim_imu_port.hpp"
#include "exotune/device/sim/virtual_can_bus.hpp"

namespace exotune::device {
namespace {

namespace ak = ak80;
constexpr std::uint64_t kTick_us = 4000;

struct BusRig {
  sim::VirtualCanBus vbus;
  sim::VirtualCanBus::Endpoint* host = vbus.Connect();
  sim::SimAk80 m1{vbus.Connect(), ak::DefaultProfile(), [] {
                    sim::SimAk80Config c;
                    c.motor_id = 1;
                    return c;
                  }()};
  sim::SimAk80 m2{vbus.Connect(), ak::DefaultProfile(), [] {
                    sim::SimAk80Config c;
                    c.motor_id = 2;
                    return c;
                  }()};
  Ak80Bus bus{host, ak::DefaultProfile(), {1, 2}};
  std::uint64_t now = 1'000'000;
  void Tick() {
    m1.Step(kTick_us * 1e-6);
    m2.Step(kTick_us * 1e-6);
    now += kTick_us;
    bus.Poll(now);
  }
};

TEST(Ak80Bus, ConfigureSendsNothingAndActivationNeedsReplies) {
  BusRig r;
  r.bus.Configure();
  EXPECT_EQ(r.m1.commands_received(), 0u);
  EXPECT_FALSE(r.m1.motor_mode());
  EXPECT_EQ(r.bus.state(0), LifecycleState::kInactive);
  EXPECT_EQ(r.bus.SendTorque(0, 1.0, r.now).code, StatusCode::kInvalid) << "not active";
  r.bus.BeginActivate(r.now);
  for (int i = 0; i < 5; ++i) r.Tick();
  EXPECT_TRUE(r.bus.all_active());
  EXPECT_TRUE(r.m1.motor_mode());
  EXPECT_NEAR(r.m1.commanded_torque_Nm(), 0.0, 0.005);  // katz zero: half an LSB
  ASSERT_TRUE(r.bus.SendTorque(1, -3.0, r.now).ok());
  r.Tick();
  EXPECT_NEAR(r.m2.commanded_torque_Nm(), -3.0, 0.01);
  EXPECT_LT(r.bus.reply_age_us(1, r.now), 2 * kTick_us);
  r.bus.BeginDeactivate(r.now);
  for (int i = 0; i < 5; ++i) r.Tick();
  EXPECT_TRUE(r.bus.all_inactive());
  EXPECT_FALSE(r.m2.motor_mode());
}

TEST(Ak80Bus, AnExitThatCannotBeSentIsRetriedUntilTheBusIsBack) {
  // The CAN interface down while assisting: the motor holds its last command, so the
  // zero torque and the exit must reach it once the bus is back, not be given up on.
  BusRig r;
  r.bus.Configure();
  r.bus.BeginActivate(r.now);
  for (int i = 0; i < 5; ++i) r.Tick();
  ASSERT_TRUE(r.bus.all_active());
  ASSERT_TRUE(r.bus.SendTorque(0, 5.0, r.now).ok());
  r.Tick();
  r.vbus.SetDown(true);
  r.bus.BeginDeactivate(r.now);
  for (int i = 0; i < 100; ++i) r.Tick();  // 0.4 s: eight step timeouts
  EXPECT_EQ(r.bus.state(0), LifecycleState::kDeactivating);
  EXPECT_FALSE(r.bus.all_inactive());
  EXPECT_EQ(r.bus.counters().unconfirmed_exits, 0u);
  EXPECT_TRUE(r.m1.motor_mode());
  EXPECT_NEAR(r.m1.commanded_torque_Nm(), 5.0, 0.01) << "what a real AK80-9 keeps applying";
  r.vbus.SetDown(false);
  for (int i = 0; i < 20; ++i) r.Tick();
  EXPECT_TRUE(r.bus.all_inactive());
  EXPECT_FALSE(r.m1.motor_mode());
  EXPECT_NEAR(r.m1.commanded_torque_Nm(), 0.0, 0.005);
  EXPECT_EQ(r.bus.counters().unconfirmed_exits, 0u) << "the exit was answered";
}

TEST(Ak80Bus, SilentMotorEndsInErrorAfterRetries) {
  BusRig r;
  r.m1.mute = true;
  r.bus.Configure();
  r.bus.BeginActivate(r.now);
  for (int i = 0; i < 60; ++i) r.Tick();
  EXPECT_EQ(r.bus.state(0), LifecycleState::kError);
  EXPECT_EQ(r.bus.error(0), MotorError::kNoReply);
  EXPECT_EQ(r.bus.state(1), LifecycleState::kActive);
}

TEST(Ak80Bus, ReplyAgeGrowsWhenRepliesStopAndStrangersAreCounted) {
  BusRig r;
  r.bus.Configure();
  r.bus.BeginActivate(r.now);
  for (int i = 0; i < 5; ++i) r.Tick();
  r.m1.mute = true;
  for (int i = 0; i < 10; ++i) {
    r.bus.SendTorque(0, 0.0, r.now);
    r.Tick();
  }
  EXPECT_GE(r.bus.reply_age_us(0, r.now), 9 * kTick_us);
  EXPECT_GE(r.bus.unanswered(0), 9u);
  // A reply from motor 9 and a 3-byte frame.
  auto* other = r.vbus.Connect();
  ak::MitReply rep;
  rep.motor_id = 9;
  other->Send(*ak::EncodeReply(ak::DefaultProfile(), rep, 0), Deadline::Now());
  CanFrame junk;
  junk.id = 0;
  junk.dlc = 3;
  other->Send(junk, Deadline::Now());
  r.Tick();
  EXPECT_EQ(r.bus.counters().unknown_motor, 1u);
  EXPECT_EQ(r.bus.counters().corrupt, 1u);
}

// The codec clamps what is beyond the profile's torque field; Ak80Bus counts it, so a
// caller that should have limited first (the daemon) can be checked for never needing it.
TEST(Ak80Bus, TorqueBeyondTheProfilesFieldIsClampedByTheCodecAndCounted) {
  BusRig r;
  r.bus.Configure();
  r.bus.BeginActivate(r.now);
  for (int i = 0; i < 5; ++i) r.Tick();
  ASSERT_TRUE(r.bus.all_active());
  ASSERT_TRUE(r.bus.SendTorque(0, 17.0, r.now).ok());
  EXPECT_EQ(r.bus.counters().clamped_commands, 0u);
  ASSERT_TRUE(r.bus.SendTorque(0, 22.0, r.now).ok());
  EXPECT_EQ(r.bus.counters().clamped_commands, 1u);
  int id = 0;
  ak::MitCommand c;
  ASSERT_EQ(ak::DecodeCommand(ak::DefaultProfile(), r.bus.last_sent(0), &id, &c),
            ak::DecodeError::kNone);
  EXPECT_NEAR(c.torque_Nm, 18.0, 0.01) << "the field's maximum, not 22 N*m";
}

// Synthetic SocketCAN error frames (linux/can/error.h), as a controller driver raises
// them through can_change_state(): the state each one reports.
CanFrame ErrorFrame(std::uint32_t cls, std::uint8_t ctrl = 0) {
  CanFrame f;
  f.error = true;
  f.id = cls;
  f.dlc = 8;
  f.data[1] = ctrl;
  return f;
}

TEST(CanErrorFrames, StateFromControllerBusOffAndRestartFrames) {
  using S = CanControllerState;
  EXPECT_EQ(ErrorFrameState(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE)), S::kPassive);
  EXPECT_EQ(ErrorFrameState(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE)), S::kPassive);
  // TX passive while RX is only at warning: the worse one counts.
  EXPECT_EQ(
      ErrorFrameState(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_RX_WARNING)),
      S::kPassive);
  EXPECT_EQ(ErrorFrameState(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING)), S::kWarning);
  EXPECT_EQ(ErrorFrameState(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE)), S::kActive);
  EXPECT_EQ(ErrorFrameState(ErrorFrame(CAN_ERR_BUSOFF)), S::kBusOff);
  EXPECT_EQ(ErrorFrameState(ErrorFrame(CAN_ERR_BUSOFF | CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE)),
            S::kBusOff);
  EXPECT_EQ(ErrorFrameState(ErrorFrame(CAN_ERR_RESTARTED)), S::kActive);
  // Frames that report no state change.
  EXPECT_FALSE(ErrorFrameState(ErrorFrame(CAN_ERR_PROT)).has_value());
  EXPECT_FALSE(ErrorFrameState(ErrorFrame(CAN_ERR_ACK)).has_value());
  EXPECT_FALSE(ErrorFrameState(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW)).has_value());
  CanFrame data = ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  data.error = false;  // a data frame with the same bytes
  EXPECT_FALSE(ErrorFrameState(data).has_value());
}

TEST(Ak80Bus, TracksTheControllerStateFromErrorFramesOnTheBus) {
  BusRig r;
  r.bus.Configure();
  r.bus.BeginActivate(r.now);
  for (int i = 0; i < 5; ++i) r.Tick();
  auto* ctl = r.vbus.Connect();  // stands in for the kernel's error frames
  EXPECT_EQ(r.bus.can_state(), CanControllerState::kActive);
  ctl->Send(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING), Deadline::Now());
  r.Tick();
  EXPECT_EQ(r.bus.can_state(), CanControllerState::kWarning);
  ctl->Send(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE), Deadline::Now());
  r.Tick();
  EXPECT_EQ(r.bus.can_state(), CanControllerState::kPassive);
  // A protocol error while passive changes nothing; a second passive report is not a
  // second episode.
  ctl->Send(ErrorFrame(CAN_ERR_PROT), Deadline::Now());
  ctl->Send(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE), Deadline::Now());
  r.Tick();
  EXPECT_EQ(r.bus.can_state(), CanControllerState::kPassive);
  EXPECT_EQ(r.bus.counters().passive_events, 1u);
  EXPECT_TRUE(r.bus.all_active()) << "error-passive still carries frames";
  ctl->Send(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE), Deadline::Now());
  r.Tick();
  EXPECT_EQ(r.bus.can_state(), CanControllerState::kActive);
  ctl->Send(ErrorFrame(CAN_ERR_BUSOFF), Deadline::Now());
  r.Tick();
  EXPECT_EQ(r.bus.can_state(), CanControllerState::kBusOff);
  EXPECT_EQ(r.bus.counters().bus_off_events, 1u);
  ctl->Send(ErrorFrame(CAN_ERR_RESTARTED), Deadline::Now());
  r.Tick();
  EXPECT_EQ(r.bus.can_state(), CanControllerState::kActive);
  EXPECT_EQ(r.bus.counters().error_frames, 7u);
}

TEST(Gx5Imu, AssemblesSamplesFromSensorAndFilterPackets) {
  sim::SimImuPort port;
  Gx5Imu imu(&port, "test");
  std::string step;
  ASSERT_TRUE(imu.Configure({}, std::chrono::milliseconds(50), &step).ok()) << step;
  sim::ImuTruth t;
  t.t_s = 1.0;
  t.pitch_rad = 0.3;
  t.accel_mps2 = {1.0, 0.0, -9.0};
  port.Stream(t);
  t.t_s = 1.004;
  port.Stream(t);
  EXPECT_EQ(imu.Poll(1), 2);
  EXPECT_NEAR(imu.latest().pitch_rad, 0.3, 1e-6);
  EXPECT_NEAR(imu.latest().accel_mps2[0], 1.0, 1e-5);
  EXPECT_TRUE(imu.latest().orientation_ok());
  port.Stream(t, /*corrupt=*/true);
  EXPECT_EQ(imu.Poll(2), 0);
  port.SetLost(true);
  imu.Poll(3);
  EXPECT_TRUE(imu.port_lost());
}

// One sample's packets as the device would send them, stamped t_s (sensor) and
// filter_t_s (filter).
std::vector<std::uint8_t> Packets(sim::SimImuPort& port, double t_s, double filter_t_s,
                                  double pitch_rad) {
  std::vector<std::uint8_t> b;
  sim::ImuTruth t;
  t.pitch_rad = pitch_rad;
  t.t_s = t_s;
  std::lock_guard<std::mutex> l(port.mutex());
  port.device().EncodeSensor(t, &b);
  t.t_s = filter_t_s;
  port.device().EncodeFilter(t, &b);
  return b;
}

TEST(Gx5Imu, SamplesWhoseTimeGoesBackwardsAreDiscardedAndCounted) {
  sim::SimImuPort port;
  Gx5Imu imu(&port, "test");
  std::string step;
  ASSERT_TRUE(imu.Configure({}, std::chrono::milliseconds(50), &step).ok()) << step;
  port.Inject(Packets(port, 1.000, 1.000, 0.10));
  port.Inject(Packets(port, 1.004, 1.004, 0.11));
  EXPECT_EQ(imu.Poll(1), 2);
  // Late (1.002 after 1.004) and repeated (1.004 again): neither is used.
  port.Inject(Packets(port, 1.002, 1.002, 0.90));
  port.Inject(Packets(port, 1.004, 1.004, 0.91));
  EXPECT_EQ(imu.Poll(2), 0);
  EXPECT_EQ(imu.counters().out_of_order, 2u);
  EXPECT_DOUBLE_EQ(imu.latest().t_device_s, 1.004);
  EXPECT_NEAR(imu.latest().pitch_rad, 0.11, 1e-6);
  EXPECT_EQ(imu.latest().seq, 2u);
  // Time goes on: used again.
  port.Inject(Packets(port, 1.008, 1.008, 0.12));
  EXPECT_EQ(imu.Poll(3), 1);
  EXPECT_NEAR(imu.latest().pitch_rad, 0.12, 1e-6);
  EXPECT_EQ(imu.counters().out_of_order, 2u);
}

TEST(Gx5Imu, AFilterPacketFromAnotherInstantIsNotPairedAndIsCounted) {
  sim::SimImuPort port;
  Gx5Imu imu(&port, "test");
  std::string step;
  ASSERT_TRUE(imu.Configure({}, std::chrono::milliseconds(50), &step).ok()) << step;
  port.Inject(Packets(port, 2.000, 2.000, 0.2));
  EXPECT_EQ(imu.Poll(1), 1);
  // The sensor packet of 2.004 with the filter packet of 2.008 (the sensor packet of
  // 2.008 and the filter packet of 2.004 lost).
  port.Inject(Packets(port, 2.004, 2.008, 0.7));
  EXPECT_EQ(imu.Poll(2), 0);
  EXPECT_EQ(imu.counters().mismatched, 1u);
  EXPECT_NEAR(imu.latest().pitch_rad, 0.2, 1e-6);
  // Within the skew (0.2 ms): the same instant, paired.
  port.Inject(Packets(port, 2.012, 2.0122, 0.3));
  EXPECT_EQ(imu.Poll(3), 1);
  EXPECT_NEAR(imu.latest().pitch_rad, 0.3, 1e-6);
  EXPECT_EQ(imu.counters().mismatched, 1u);
}

TEST(Gx5Imu, StuckAfterRepeatedIdenticalReadings) {
  sim::SimImuPort port;
  ImuDriverOptions o;
  o.stuck_samples = 10;
  Gx5Imu imu(&port, "test", o);
  std::string step;
  ASSERT_TRUE(imu.Configure({}, std::chrono::milliseconds(50), &step).ok());
  sim::ImuTruth t;
  for (int i = 0; i < 12; ++i) {
    t.t_s = 0.004 * i;
    port.Stream(t);
    imu.Poll(std::uint64_t(i));
  }
  EXPECT_TRUE(imu.stuck());
  t.pitch_rad = 0.01;
  t.t_s = 1.0;
  port.Stream(t);
  imu.Poll(100);
  EXPECT_FALSE(imu.stuck());
}

TEST(ImuGeometry, SegmentAngleAndAccelerationsUndoTheMounting) {
  // A thigh at 0.4 rad with the IMU tilted by 0.05 rad: the IMU pitch is 0.45, and its
  // axes see the thigh-frame specific force rotated by 0.05.
  const double th = 0.4, d = 0.05, g = 9.80665;
  const double fx = g * std::sin(th) + 2.0, fz = -g * std::cos(th);
  ImuSample s;
  s.pitch_rad = th + d;
  s.accel_mps2 = {std::cos(d) * fx - std::sin(d) * fz, 0.0, std::sin(d) * fx + std::cos(d) * fz};
  const ImuMounting m{1.0, d};
  EXPECT_NEAR(SegmentAngle(s, m), th, 1e-12);
  EXPECT_NEAR(NormalSpecificForce(s, m), fx, 1e-9);
  // Vertical specific force at rest, any pitch: g.
  ImuSample r;
  r.pitch_rad = -0.3;
  r.accel_mps2 = {g * std::sin(-0.3), 0.0, -g * std::cos(-0.3)};
  EXPECT_NEAR(VerticalSpecificForce(r), g, 1e-9);
  // The torso: pitch = -(lean) + error.
  ImuSample t;
  t.pitch_rad = -0.2 + 0.06;
  EXPECT_NEAR(SegmentAngle(t, ImuMounting{-1.0, -0.06}), 0.2, 1e-12);
}

TEST(StandingCalibrator, AveragesStillStandingAndRefusesMotion) {
  StandingCalibrator c;
  ImuSample s;
  s.euler_valid = true;
  s.filter_state = 2;
  for (int i = 0; i < 200; ++i) {
    s.pitch_rad = 0.05 + 0.001 * std::sin(i * 0.1);
    c.Add(s, 1.0);
  }
  double off = 0;
  const char* why = nullptr;
  ASSERT_TRUE(c.Result(0.0, &off, &why));
  EXPECT_NEAR(off, 0.05, 0.001);
  s.gyro_rad_s = {0.0, 1.0, 0.0};
  c.Add(s, 1.0);
  EXPECT_FALSE(c.Result(0.0, &off, &why));
  EXPECT_NE(std::string(why).find("moved"), std::string::npos);
}

}  // namespace
}  // namespace exotune::device
