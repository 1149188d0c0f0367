// EstopFrameProbe: `exotune-controller --estop-log FILE` (app/controller/README.md). When
// did the zero-torque frame of an e-stop go onto the CAN bus?
//
// The probe is a CanBus in front of the motors' bus (the simulator's in-process bus or
// SocketCAN); the runtime's Ak80Bus sends and receives through it. In Send, the first
// frame after the loop took an e-stop that is a motor's zero-torque MIT command (byte for
// byte what EncodeCommand makes of 0 N·m) is timestamped right after the bus accepted it
// and queued for the daemon's main thread, which writes it to the file.
//
// Why this is exact: the loop takes an e-stop at step 4 of a tick and writes the motors
// at step 7, on the same thread that calls Send; so the frame noted is the one the
// e-stop's tick sent (DeviceRuntime::estops_taken() says when the loop took one). The
// time is CLOCK_MONOTONIC in µs, the clock of the link's t_*_us fields, so a console on
// the same host subtracts its own send time (tests/bench/link_bench.sh: link.estop_p99_ms).
// On the in-process bus "accepted" means delivered to the motors' endpoints; on SocketCAN
// it means queued in the kernel for the interface.
//
// Thread safety: Send/Receive from the loop thread (Configure's reads from the thread
// that runs it before the loop starts); Take from one other thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/can_bus.hpp"
#include "runtime/spsc_queue.hpp"

namespace exotune::runtime {

class DeviceRuntime;

class EstopFrameProbe final : public device::CanBus {
 public:
  struct Frame {
    std::uint64_t t_us = 0;   // CLOCK_MONOTONIC, right after the bus accepted the frame
    int motor_id = 0;         // the motor the frame was for
    std::uint32_t estop = 0;  // e-stops the loop has taken so far (1 for the first)
  };

  // `bus`: the motors' bus (not owned, outlives the probe).
  EstopFrameProbe(device::CanBus* bus, const device::ak80::FirmwareProfile& profile,
                  const std::array<int, 2>& motor_ids);

  // The runtime whose e-stops are watched; before its loop starts.
  void Attach(const DeviceRuntime* rt) { rt_ = rt; }

  device::Status Send(const device::CanFrame& f, device::Deadline deadline) override;
  device::Status Receive(device::CanFrame* f, device::Deadline deadline) override {
    return bus_->Receive(f, deadline);
  }

  // The next noted frame (false when none is waiting). 64 are kept; a reader that falls
  // further behind loses the newest (counted in dropped()).
  bool Take(Frame* f) noexcept { return queue_.TryPop(f); }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  device::CanBus* bus_;
  const DeviceRuntime* rt_ = nullptr;
  std::array<int, 2> motor_ids_;
  std::array<device::CanFrame, 2> zero_{};  // each motor's zero-torque command
  std::uint32_t seen_ = 0;                  // loop thread: e-stops already answered
  bool armed_ = false;                      // loop thread: waiting for the zero frame
  SpscQueue<Frame, 64> queue_;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace exotune::runtime
