// The simulated exoskeleton behind real interfaces (`exotune-controller sim-rig`): the
// same SimExoskeleton as --sim, but its two AK80-9s answer on a real CAN bus (a
// SocketCAN interface: vcan, or a USB adapter looped to the daemon's) and its three
// GX5s stream on pseudo-terminals. A daemon started in hardware mode,
// `exotune-controller --can IFACE --imu-left /dev/pts/N ...`, then runs its SocketCAN
// and termios transports for real against a wearer it cannot tell from the hardware.
// For lab engineers at the bench, and for the hardware-mode test in the qemu guest
// (tests/device/hardware_mode_test.sh).
//
// Pump(now) is one pass: the host's frames and bytes go to the simulated devices, the
// world advances to `now`, and the devices' replies and samples go back on the wire.
// The caller waits for traffic (or 1 ms) between passes. The world's clock (the
// scenario's times) starts at the host's first CAN frame (its loop activating the
// motors); until then the GX5s answer the start-up commands but do not stream.
//
// A scheduled imu_lost hangs the pseudo-terminal up (both ends closed): the host sees
// an unplugged adapter, which does not come back. CAN faults that live in the kernel
// (bus-off, error-passive, interface down) are the real kernel's here (ip link set
// IFACE down); the simulator's own error frames are not forwarded.
//
// Thread safety: one thread.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <vector>

#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/can_bus.hpp"
#include "exotune/device/sim/pty_wire.hpp"
#include "runtime/sim_exo.hpp"

namespace exotune::runtime {

struct SimRigStats {
  std::uint64_t frames_to_motors = 0;    // host frames put onto the simulated bus
  std::uint64_t frames_from_motors = 0;  // replies put onto the wire
  std::uint64_t wire_send_failures = 0;  // replies the wire refused (interface down, full)
  std::uint64_t wire_errors = 0;         // error frames or receive errors seen on the wire
  struct Motor {
    std::uint64_t commands = 0;  // MIT commands addressed to this motor
    std::uint64_t enter = 0, exit = 0, zero = 0;
    double max_abs_torque_Nm = 0.0;  // largest feed-forward torque commanded
    double last_torque_Nm = 0.0;     // the last command's feed-forward torque
    double last_command_s = -1.0;    // rig time of the last command
  };
  std::array<Motor, 2> motor{};
  std::array<std::uint64_t, 3> imu_bytes_to_host{};
  std::array<std::uint64_t, 3> imu_bytes_from_host{};
  std::array<bool, 3> imu_hung_up{};
};

class SimRig {
 public:
  // Frames as they pass: to_motors true for the host's, false for the motors' replies.
  using FrameObserver = std::function<void(const device::CanFrame&, bool to_motors, double t_s)>;

  SimRig(SimExoskeleton* world, device::CanBus* wire, std::array<device::sim::PtyWire*, 3> imus,
         const device::ak80::FirmwareProfile& profile, std::array<int, 2> motor_ids = {1, 2});

  void Pump(std::uint64_t now_us);
  void set_observer(FrameObserver f) { observer_ = std::move(f); }
  const SimRigStats& stats() const { return stats_; }

 private:
  void Note(const device::CanFrame& f, double t_s);
  void ImusToHost();  // the GX5s' bytes onto their ttys, none cut (pending_)

  SimExoskeleton* world_;
  device::CanBus* wire_;
  std::array<device::sim::PtyWire*, 3> imus_;
  // Bytes read from a simulated GX5 that its tty would not take yet: written first on
  // the next pass, so the rig never cuts a packet (the GX5's own buffer is where a host
  // that does not read loses data, as with the real device).
  std::array<std::vector<std::uint8_t>, 3> pending_;
  const device::ak80::FirmwareProfile* profile_;
  std::array<int, 2> motor_ids_;
  FrameObserver observer_;
  SimRigStats stats_;
  bool started_ = false;
  std::uint64_t t0_us_ = 0;
};

}  // namespace exotune::runtime
