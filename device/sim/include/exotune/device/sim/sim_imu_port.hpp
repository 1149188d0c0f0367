// A simulated GX5 behind the SerialPort seam, in process: bytes the host writes go to
// the SimMipImu at once (its ACK/NACK replies become readable immediately), and the
// simulated exoskeleton streams samples into the read side. Faults to script: the port
// disappearing (kClosed, like an unplugged USB adapter), corrupt bytes, silence.
//
// Thread safety: Read/Write and the simulator's calls may come from different threads.
#pragma once

#include <cstdint>
#include <deque>
#include <mutex>
#include <vector>

#include "exotune/device/serial_port.hpp"
#include "exotune/device/sim/sim_imu.hpp"

namespace exotune::device::sim {

class SimImuPort final : public SerialPort {
 public:
  SimImuPort() = default;

  Status Read(std::span<std::uint8_t> buf, std::size_t* n, Deadline deadline) override;
  Status Write(std::span<const std::uint8_t> bytes, Deadline deadline) override;

  // --- the simulator's side ---
  // Streams one sample (both packets, as far as the device's streams are enabled).
  // corrupt: one payload byte of each packet is flipped (the checksum no longer holds).
  void Stream(const ImuTruth& truth, bool corrupt = false);
  // Raw bytes onto the wire (line noise, a corrupt packet).
  void Inject(std::span<const std::uint8_t> bytes);
  // The port went away: Read/Write fail with kClosed until restored.
  void SetLost(bool lost);
  bool streaming();
  // Direct access to the device model (filter state, NACKs, mute). Lock with mutex().
  SimMipImu& device() { return imu_; }
  std::mutex& mutex() { return mu_; }
  std::uint64_t bytes_streamed() const { return streamed_; }

  static constexpr std::size_t kBufferLimit = 64 * 1024;  // like a tty buffer; oldest lost

 private:
  std::mutex mu_;
  SimMipImu imu_;
  std::deque<std::uint8_t> rx_;
  std::vector<std::uint8_t> scratch_;
  bool lost_ = false;
  std::uint64_t streamed_ = 0;
};

}  // namespace exotune::device::sim
