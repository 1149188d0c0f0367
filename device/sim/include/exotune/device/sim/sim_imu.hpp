// A simulated MicroStrain 3DM-GX5 speaking real MIP bytes: it answers the start-up
// commands with ACK/NACK and encodes samples as the sensor (0x80) and filter (0x82)
// packets the real device streams. Transport-free: bytes in, bytes out, so it can sit
// behind a pseudo-terminal, an in-process pipe or a test buffer.
//
// Thread safety: none; one owner.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "exotune/device/mip_codec.hpp"

namespace exotune::device::sim {

inline constexpr double kStandardGravity_mps2 = 9.80665;

// What the IMU "measures" at one instant (sensor frame).
struct ImuTruth {
  double t_s = 0.0;                                 // device time (GPS time of week)
  std::array<double, 3> accel_mps2{0, 0, 9.80665};  // specific force
  std::array<double, 3> gyro_rad_s{};
  double roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;
};

class SimMipImu {
 public:
  // Host bytes in; command replies are appended to `out`.
  void HandleHostBytes(std::span<const std::uint8_t> in, std::vector<std::uint8_t>* out);

  // Streaming: resumed and at least one stream enabled.
  bool streaming() const { return resumed_ && (imu_enabled_ || filter_enabled_); }
  bool imu_enabled() const { return imu_enabled_; }
  bool filter_enabled() const { return filter_enabled_; }

  // Appends one sensor packet (accel, gyro, GPS timestamp) and one filter packet
  // (timestamp, status, Euler) for `truth`, as far as those streams are enabled.
  void EncodeSample(const ImuTruth& truth, std::vector<std::uint8_t>* out) const;
  // Both packets regardless of the stream state (tests that need no start-up).
  void EncodeSampleAlways(const ImuTruth& truth, std::vector<std::uint8_t>* out) const;

  // Faults and behaviours to script.
  std::uint16_t filter_state = 2;            // 2 = run, solution valid
  std::optional<std::uint8_t> nack_command;  // answer this command with a NACK
  bool mute = false;                         // never answer commands
  std::uint64_t commands_seen = 0;
  // What Get Base Rate answers [Hz]: a GX5-25's 1 kHz IMU and 500 Hz filter by default.
  // (Streaming happens when the owner calls EncodeSample; the decimations are recorded
  // below, not applied.)
  std::uint16_t imu_base_rate_hz = 1000;
  std::uint16_t filter_base_rate_hz = 500;
  // The last message formats written (0x0C/0x08 IMU, 0x0C/0x0A filter).
  std::vector<mip::StreamEntry> imu_format, filter_format;

  // One sample's sensor (0x80) or filter (0x82) packet, stamped t.t_s, appended to *out
  // whatever the streams' state (tests script out-of-order and mismatched packets).
  void EncodeSensor(const ImuTruth& t, std::vector<std::uint8_t>* out) const;
  void EncodeFilter(const ImuTruth& t, std::vector<std::uint8_t>* out) const;

 private:
  void Reply(std::uint8_t set, std::uint8_t cmd, std::uint8_t code,
             std::vector<std::uint8_t>* out) const;
  void ReplyRate(std::uint8_t cmd, std::uint8_t reply_desc, std::uint16_t rate,
                 std::vector<std::uint8_t>* out) const;
  void Handle(const mip::Packet& p, std::vector<std::uint8_t>* out);

  mip::Parser parser_;
  bool resumed_ = false;
  bool imu_enabled_ = false;
  bool filter_enabled_ = false;
};

}  // namespace exotune::device::sim
