// sim-rig on this host (runtime/sim_rig.hpp): the daemon's runtime on the rig's wires, a
// virtual CAN bus standing in for the kernel's (which this host lacks; the qemu test
// device.hardware_mode_in_qemu has the real one) and three real pseudo-terminals opened
// with the runtime's own termios transport. The rig runs on its own thread, as its
// process does; the runtime ticks at 250 Hz of real time.
#include "runtime/sim_rig.hpp"

#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "exotune/device/serial_port.hpp"
#include "exotune/device/sim/pty_wire.hpp"
#include "exotune/device/sim/virtual_can_bus.hpp"
#include "runtime/device_runtime.hpp"
#include "runtime/sim_exo.hpp"

namespace exotune::runtime {
namespace {

namespace ak80 = device::ak80;
const std::string kNormative = std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";

std::uint64_t NowUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::uint64_t(ts.tv_sec) * 1'000'000u + std::uint64_t(ts.tv_nsec) / 1000u;
}

struct HostRig {
  explicit HostRig(const std::string& scenario) {
    SimExoConfig wc;
    wc.imu_rate_hz = 250.0;
    world = std::make_unique<SimExoskeleton>(Scenario::FromText(scenario, kNormative, "test"),
                                             ak80::DefaultProfile(), wc);
    host_end = wire.Connect();
    rig_end = wire.Connect();
    for (auto& p : ptys) p = std::make_unique<device::sim::PtyWire>();
    rig = std::make_unique<SimRig>(
        world.get(), rig_end,
        std::array<device::sim::PtyWire*, 3>{ptys[0].get(), ptys[1].get(), ptys[2].get()},
        ak80::DefaultProfile());
    for (std::size_t i = 0; i < 3; ++i)
      ports[i] = std::make_unique<device::PosixSerialPort>(ptys[i]->slave_path(), 921600);
    pump = std::thread([this] {
      while (!stop) {
        rig->Pump(NowUs());
        std::this_thread::sleep_for(std::chrono::microseconds(300));
      }
    });
  }
  ~HostRig() {
    stop = true;
    pump.join();
  }
  DeviceSet devices() { return {host_end, {ports[0].get(), ports[1].get(), ports[2].get()}}; }

  device::sim::VirtualCanBus wire;
  device::sim::VirtualCanBus::Endpoint* host_end;
  device::sim::VirtualCanBus::Endpoint* rig_end;
  std::unique_ptr<SimExoskeleton> world;
  std::array<std::unique_ptr<device::sim::PtyWire>, 3> ptys;
  std::array<std::unique_ptr<device::PosixSerialPort>, 3> ports;
  std::unique_ptr<SimRig> rig;
  std::atomic<bool> stop{false};
  std::thread pump;
};

// Ticks the runtime at 250 Hz of real time for `seconds` (or until finished).
void RunFor(DeviceRuntime& rt, double seconds) {
  const std::uint64_t t0 = NowUs();
  std::uint64_t next = t0;
  while (NowUs() - t0 < std::uint64_t(seconds * 1e6) && !rt.finished()) {
    next += 4000;
    const std::uint64_t now = NowUs();
    if (next > now) std::this_thread::sleep_for(std::chrono::microseconds(next - now));
    rt.Tick(NowUs());
  }
}

RuntimeConfig Config() {
  RuntimeConfig c;
  c.autostart = true;
  c.autostart_loa = 0.5;
  // A shared test machine stalls now and then: the supervision must not latch on that.
  c.overrun_fault_s = 0.5;
  c.reply_timeout_s = 0.2;
  // The GX5 bytes come from the rig's own thread through real ptys, not in step with the
  // tick: after a stall the catch-up ticks may run before fresh bytes arrive. As in
  // hardware_mode_test.sh, a stale IMU is only a fault after 0.2 s here (20 ms by default).
  c.params[controller::ParamId::kSafetyStaleTimeout] = 0.2;
  return c;
}

TEST(SimRig, TheRuntimeOnTheRigsWiresAssistsAndLosesNoSample) {
  HostRig h("seed 4\nstand 1\nwalk natural 30\n");
  DeviceRuntime rt(Config(), h.devices());
  rt.Configure();  // the GX5 start-up sequence over the ptys, answered by the rig
  RunFor(rt, 4.0);
  const RuntimeStatus s = rt.status();
  EXPECT_EQ(s.state, RunState::kAssisting) << unsigned(s.fault);
  EXPECT_EQ(s.fault, controller::Fault::kNone);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_GT(s.imu[i].samples, 800u) << i;
    EXPECT_EQ(s.imu[i].rejected, 0u) << i;
    EXPECT_EQ(s.imu[i].out_of_order, 0u) << i;
    EXPECT_EQ(s.imu[i].mismatched, 0u) << i;
  }
  rt.RequestShutdown();
  RunFor(rt, 3.0);
  EXPECT_TRUE(rt.finished());
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(rt.status().imu[i].rejected, 0u) << i << ": through the shutdown too";
  h.stop = true;
  h.pump.join();
  h.stop = false;
  h.pump = std::thread([] {});
  const SimRigStats& st = h.rig->stats();
  for (std::size_t m = 0; m < 2; ++m) {
    EXPECT_EQ(st.motor[m].enter, 1u) << m;
    EXPECT_GE(st.motor[m].exit, 1u) << m;
    EXPECT_GT(st.motor[m].commands, 500u) << m;
    EXPECT_GT(st.motor[m].max_abs_torque_Nm, 1.0) << m;
    EXPECT_LE(std::fabs(st.motor[m].last_torque_Nm), 0.01) << m;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_GT(st.imu_bytes_from_host[i], 0u) << i;
    EXPECT_GT(st.imu_bytes_to_host[i], 50'000u) << i;
    EXPECT_FALSE(st.imu_hung_up[i]);
  }
}

TEST(SimRig, AHostThatStopsReadingLosesOnlyWhatTheBuffersCouldNotHold) {
  // The host stops reading for 3 s while the GX5s stream: about 80 kB per IMU at 250 Hz,
  // more than the simulated GX5's 64 kB buffer. What overflowed is lost as from a real
  // device (one rejected stretch where the stream resumes); the rig cuts no packet itself,
  // and the stream is whole again afterwards.
  HostRig h("seed 4\nstand 1\nwalk natural 30\n");
  DeviceRuntime rt(Config(), h.devices());
  rt.Configure();
  RunFor(rt, 1.0);
  const RuntimeStatus before = rt.status();
  std::this_thread::sleep_for(std::chrono::seconds(3));
  RunFor(rt, 2.0);
  const RuntimeStatus s = rt.status();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(before.imu[i].rejected, 0u) << i;
    EXPECT_LE(s.imu[i].rejected, 1u) << i;
    EXPECT_EQ(s.imu[i].out_of_order, 0u) << i;
    EXPECT_GT(s.imu[i].samples, before.imu[i].samples + 400) << i << ": streaming again";
  }
}

TEST(SimRig, ALostImuHangsItsTtyUpAndTheRuntimeLatchesTheSerialFault) {
  HostRig h("seed 4\nstand 1\nwalk natural 30\nat 3 imu_lost torso\n");
  DeviceRuntime rt(Config(), h.devices());
  rt.Configure();
  RunFor(rt, 4.5);
  const RuntimeStatus s = rt.status();
  EXPECT_EQ(s.fault, controller::Fault::kImuSerialLost);
  EXPECT_TRUE(s.imu[2].port_lost);
  EXPECT_FALSE(s.imu[0].port_lost);
  rt.RequestShutdown();
  RunFor(rt, 3.0);
  EXPECT_TRUE(rt.finished());
}

}  // namespace
}  // namespace exotune::runtime
