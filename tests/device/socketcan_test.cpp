// SocketCanBus on a real kernel CAN stack (vcan). This machine's kernel has no AF_CAN,
// so qemu_can_test.sh boots a Debian kernel under qemu and runs this binary inside it
// (device/README.md). Interfaces: $EXOTUNE_VCAN (default vcan0) for traffic, and
// $EXOTUNE_VCAN_DOWN (default vcan1), which the down/up test toggles with ip(8).
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <system_error>
#include <thread>
#include <vector>

#include "exotune/device/ak80_actuator.hpp"
#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/can_bus.hpp"

namespace exotune::device {
namespace {

using namespace std::chrono_literals;

std::string Iface(const char* env, const char* def) {
  const char* v = std::getenv(env);
  return v ? v : def;
}
const std::string kBus = Iface("EXOTUNE_VCAN", "vcan0");
const std::string kDownBus = Iface("EXOTUNE_VCAN_DOWN", "vcan1");

CanFrame Std(std::uint32_t id, std::initializer_list<std::uint8_t> data) {
  CanFrame f;
  f.id = id;
  f.dlc = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data.begin());
  return f;
}

// Empties whatever is queued on a bus.
void Drain(SocketCanBus& b) {
  CanFrame f;
  while (b.Receive(&f, Deadline::Now()).code != StatusCode::kTimeout) {
  }
}

TEST(SocketCanBus, UnknownInterfaceThrowsWithItsName) {
  try {
    SocketCanBus bus("nosuchcan9", {});
    FAIL() << "no exception";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchcan9"), std::string::npos) << e.what();
  }
}

TEST(SocketCanBus, FrameSentOnOneSocketArrivesOnAnother) {
  SocketCanBus a(kBus, {}), b(kBus, {});
  const CanFrame cmd = Std(0x001, {0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF});
  ASSERT_TRUE(a.Send(cmd, Deadline::In(100ms)).ok());
  CanFrame got;
  ASSERT_TRUE(b.Receive(&got, Deadline::In(1s)).ok());
  EXPECT_EQ(got, cmd);
  EXPECT_EQ(a.stats().sent, 1u);
  EXPECT_EQ(b.stats().received, 1u);
}

TEST(SocketCanBus, OwnFramesAreNotReadBack) {
  SocketCanBus a(kBus, {});
  ASSERT_TRUE(a.Send(Std(0x001, {1}), Deadline::In(100ms)).ok());
  CanFrame got;
  EXPECT_EQ(a.Receive(&got, Deadline::In(50ms)).code, StatusCode::kTimeout);
}

TEST(SocketCanBus, FiltersPassOnlyMatchingFrames) {
  SocketCanBus a(kBus, {});
  SocketCanBus::Options o;
  o.filters = {CanFilter::Standard(0x001)};
  SocketCanBus b(kBus, o);
  CanFrame ext = Std(0x001, {3});
  ext.extended = true;
  ASSERT_TRUE(a.Send(Std(0x002, {1}), Deadline::In(100ms)).ok());
  ASSERT_TRUE(a.Send(ext, Deadline::In(100ms)).ok());
  ASSERT_TRUE(a.Send(Std(0x001, {2}), Deadline::In(100ms)).ok());
  CanFrame got;
  ASSERT_TRUE(b.Receive(&got, Deadline::In(1s)).ok());
  EXPECT_EQ(got, Std(0x001, {2}));
  EXPECT_EQ(b.Receive(&got, Deadline::In(50ms)).code, StatusCode::kTimeout);
}

TEST(SocketCanBus, ReceiveWaitsUntilTheDeadlineAndNoLonger) {
  SocketCanBus b(kBus, {});
  CanFrame got;
  const auto t0 = Clock::now();
  EXPECT_EQ(b.Receive(&got, Deadline::In(30ms)).code, StatusCode::kTimeout);
  const auto waited = Clock::now() - t0;
  EXPECT_GE(waited, 29ms);
  EXPECT_LT(waited, 500ms);
}

TEST(SocketCanBus, FramesFromThisHostCanBeDropped) {
  SocketCanBus a(kBus, {});
  SocketCanBus::Options o;
  o.drop_local_frames = true;
  SocketCanBus b(kBus, o);
  ASSERT_TRUE(a.Send(Std(0x001, {1}), Deadline::In(100ms)).ok());
  CanFrame got;
  EXPECT_EQ(b.Receive(&got, Deadline::In(50ms)).code, StatusCode::kTimeout);
  EXPECT_EQ(b.stats().local_dropped, 1u);
}

CanFrame ErrorFrame(std::uint32_t cls, std::uint8_t ctrl = 0) {
  CanFrame f;
  f.error = true;
  f.id = cls;
  f.dlc = 8;
  f.data[1] = ctrl;
  return f;
}

// vcan has no controller, so the error frames a real controller would raise are
// injected from another socket, as `cansend vcan0 20000040#...` would.
TEST(SocketCanBus, ErrorPassiveAndBusOffAreDetectedAndReported) {
  SocketCanBus injector(kBus, {}), bus(kBus, {});
  CanFrame got;
  ASSERT_TRUE(
      injector.Send(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE), Deadline::In(100ms)).ok());
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kBusErrorPassive);
  EXPECT_TRUE(got.error);
  EXPECT_EQ(bus.state(), CanControllerState::kPassive);

  ASSERT_TRUE(injector.Send(ErrorFrame(CAN_ERR_BUSOFF), Deadline::In(100ms)).ok());
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kBusOff);
  EXPECT_EQ(bus.state(), CanControllerState::kBusOff);
  EXPECT_EQ(bus.stats().bus_off_events, 1u);
  EXPECT_EQ(bus.Send(Std(0x001, {0}), Deadline::In(10ms)).code, StatusCode::kBusOff);

  ASSERT_TRUE(injector.Send(ErrorFrame(CAN_ERR_RESTARTED), Deadline::In(100ms)).ok());
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kErrorFrame);
  EXPECT_EQ(bus.state(), CanControllerState::kActive);
  EXPECT_TRUE(bus.Send(Std(0x001, {0}), Deadline::In(10ms)).ok());
  Drain(injector);
}

// The way back: a driver's can_change_state() reports warning and error-active again
// (CAN_ERR_CRTL_ACTIVE) as error frames too; each passive episode is counted once.
TEST(SocketCanBus, ErrorPassiveEpisodesAndTheWayBackToErrorActive) {
  SocketCanBus injector(kBus, {}), bus(kBus, {});
  CanFrame got;
  auto inject = [&](std::uint8_t ctrl) {
    ASSERT_TRUE(injector.Send(ErrorFrame(CAN_ERR_CRTL, ctrl), Deadline::In(100ms)).ok());
  };
  inject(CAN_ERR_CRTL_TX_WARNING);
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kErrorFrame);
  EXPECT_EQ(bus.state(), CanControllerState::kWarning);
  inject(CAN_ERR_CRTL_RX_PASSIVE);
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kBusErrorPassive);
  inject(CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_RX_WARNING);
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kBusErrorPassive);
  EXPECT_EQ(bus.state(), CanControllerState::kPassive);
  EXPECT_EQ(bus.stats().passive_events, 1u);
  EXPECT_TRUE(bus.Send(Std(0x001, {0}), Deadline::In(10ms)).ok()) << "passive still sends";
  inject(CAN_ERR_CRTL_ACTIVE);
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kErrorFrame);
  EXPECT_EQ(bus.state(), CanControllerState::kActive);
  inject(CAN_ERR_CRTL_TX_PASSIVE);
  EXPECT_EQ(bus.Receive(&got, Deadline::In(1s)).code, StatusCode::kBusErrorPassive);
  EXPECT_EQ(bus.stats().passive_events, 2u);
  Drain(injector);
}

// The actuator bus judges the same frames through the kernel's stack: what the daemon's
// error-passive supervision reads (Ak80Bus::can_state).
TEST(SocketCanBus, Ak80BusSeesErrorPassiveFromTheKernelsErrorFrames) {
  SocketCanBus injector(kBus, {}), host(kBus, {});
  Ak80Bus bus(&host, ak80::DefaultProfile(), {1, 2});
  bus.Configure();
  ASSERT_TRUE(
      injector.Send(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE), Deadline::In(100ms)).ok());
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(bus.Poll(1000).code, StatusCode::kBusErrorPassive);
  EXPECT_EQ(bus.can_state(), CanControllerState::kPassive);
  EXPECT_EQ(bus.counters().passive_events, 1u);
  ASSERT_TRUE(
      injector.Send(ErrorFrame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE), Deadline::In(100ms)).ok());
  std::this_thread::sleep_for(20ms);
  bus.Poll(2000);
  EXPECT_EQ(bus.can_state(), CanControllerState::kActive);
  Drain(injector);
}

TEST(SocketCanBus, ErrorFramesAreNotSeenWhenNotSubscribed) {
  SocketCanBus injector(kBus, {});
  SocketCanBus::Options o;
  o.error_frames = false;
  SocketCanBus bus(kBus, o);
  ASSERT_TRUE(injector.Send(ErrorFrame(CAN_ERR_BUSOFF), Deadline::In(100ms)).ok());
  CanFrame got;
  EXPECT_EQ(bus.Receive(&got, Deadline::In(50ms)).code, StatusCode::kTimeout);
}

int Ip(const std::string& args) { return std::system(("ip link set " + args).c_str()); }

TEST(SocketCanBus, InterfaceDownIsReportedOnSendAndReceive) {
  SocketCanBus bus(kDownBus, {});
  ASSERT_TRUE(bus.Send(Std(0x001, {0}), Deadline::In(100ms)).ok());
  ASSERT_EQ(Ip(kDownBus + " down"), 0);
  CanFrame got;
  EXPECT_EQ(bus.Receive(&got, Deadline::In(200ms)).code, StatusCode::kInterfaceDown);
  EXPECT_EQ(bus.Send(Std(0x001, {0}), Deadline::In(100ms)).code, StatusCode::kInterfaceDown);
  ASSERT_EQ(Ip(kDownBus + " up"), 0);
  EXPECT_TRUE(bus.Send(Std(0x001, {0}), Deadline::In(100ms)).ok());
}

// A motor thread answers MIT commands with replies, both packed by the codec: the codec
// and the transport together, over the kernel's CAN stack.
TEST(SocketCanBus, MitCommandAndReplyRoundTrip) {
  namespace ak80 = exotune::device::ak80;
  const ak80::FirmwareProfile& prof = ak80::DefaultProfile();
  SocketCanBus::Options host_opts;
  SocketCanBus host(kBus, host_opts);
  SocketCanBus::Options motor_opts;
  motor_opts.filters = {CanFilter::Standard(0x005)};
  SocketCanBus motor(kBus, motor_opts);
  std::thread m([&] {
    for (int i = 0; i < 100; ++i) {
      CanFrame cmd;
      if (!motor.Receive(&cmd, Deadline::In(1s)).ok()) return;
      int id = 0;
      ak80::MitCommand c;
      if (ak80::DecodeCommand(prof, cmd, &id, &c) != ak80::DecodeError::kNone) continue;
      ak80::MitReply r;
      r.motor_id = static_cast<std::uint8_t>(id);
      r.position_rad = c.position_rad;
      r.torque_Nm = c.torque_Nm;
      r.temperature_C = 30;
      r.error_code = 0;
      motor.Send(*ak80::EncodeReply(prof, r, 0x000), Deadline::In(100ms));
    }
  });
  std::vector<double> rtt_us;
  int good = 0;
  for (int i = 0; i < 100; ++i) {
    const double t = -5.0 + 0.1 * i;
    const ak80::EncodeResult e = ak80::EncodeCommand(prof, 5, {0.01 * i, 0, 0, 0, t});
    ASSERT_TRUE(e.ok());
    const auto t0 = Clock::now();
    ASSERT_TRUE(host.Send(e.frame, Deadline::In(100ms)).ok());
    CanFrame f;
    ak80::MitReply r;
    // Skip anything that is not motor 5's reply (match on data[0] and DLC, not the ID).
    for (;;) {
      ASSERT_TRUE(host.Receive(&f, Deadline::In(1s)).ok());
      if (ak80::DecodeReply(prof, f, &r, 5) == ak80::DecodeError::kNone) break;
    }
    rtt_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (std::abs(r.torque_Nm - t) < 0.02 && std::abs(r.position_rad - 0.01 * i) < 0.001) ++good;
  }
  m.join();
  EXPECT_EQ(good, 100);
  std::sort(rtt_us.begin(), rtt_us.end());
  std::printf(
      "[ measure ] CAN_RAW command/reply round trip on %s: p50 %.0f us, max %.0f us "
      "(emulated guest; says nothing about hardware)\n",
      kBus.c_str(), rtt_us[rtt_us.size() / 2], rtt_us.back());
}

}  // namespace
}  // namespace exotune::device
