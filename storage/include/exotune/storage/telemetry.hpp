// Telemetry samples and their compact chunk encoding.
//
// A recording is a sequence of chunks (rows of recording_chunks), each holding up to a
// few hundred consecutive samples. The chunk codec (version 1):
//   - every channel is quantised to int16 with a fixed resolution (kQuant below);
//     values beyond the range saturate, NaN is stored as the sentinel -32768 and reads
//     back as NaN (R7: "not available" stays representable);
//   - time is stored as the first sample's t_us plus zig-zag varint deltas;
//   - channels are stored planar (all samples of channel 0, then channel 1, ...) as
//     little-endian int16 deltas from the previous sample, which makes smooth signals
//     mostly small numbers;
//   - the body is deflated with zlib (level 1) when that makes it smaller, and carries
//     a CRC-32, so a damaged chunk is refused instead of read back as wrong values.
// Worst case (incompressible noise, time jitter): 3 (time) + 2 * 14 + 2 (fault) + 1
// (flags) = 34 bytes per sample plus a small header per chunk, i.e. about 31 MB per
// hour at 250 Hz, so the 50 MB/h bound holds whatever the signals are; typical gait
// telemetry deflates to a fraction of that.
//
// Thread safety: the functions are pure and reentrant.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace exotune::storage {

// One side (hip) in one tick. Flexion positive; torque in N·m at the joint.
struct SideTelemetry {
  float hip_rad = 0.0f;        // hip angle the law used
  float hip_vel_rad_s = 0.0f;  // filtered hip velocity
  float tau_cmd_Nm = 0.0f;     // commanded torque (after limits)
  float tau_meas_Nm = 0.0f;    // measured torque reported by the actuator
  float power_W = 0.0f;        // joint power delivered, tau_meas * hip_vel
  float alpha = 0.0f;          // descent certainty of this side [0, 1]
};

// Heel-strike flags (bit set: a heel strike was detected on that side this tick).
inline constexpr std::uint8_t kHeelStrikeLeft = 1u << 0;
inline constexpr std::uint8_t kHeelStrikeRight = 1u << 1;

struct TelemetrySample {
  std::int64_t t_us = 0;                // device clock, microseconds
  std::array<SideTelemetry, 2> side{};  // [controller::Side::kLeft], [kRight]
  float beta = 0.0f;                    // gait / sit-to-stand blend [0, 1]
  float loa = 0.0f;                     // level of assistance in use [0, 1]
  std::uint16_t fault = 0;              // controller::Fault code (0 = none)
  std::uint8_t heel_strike = 0;         // kHeelStrikeLeft | kHeelStrikeRight
};

// Quantisation: resolution (one int16 step, SI units) of each float channel.
// Range is +-32767 steps: angles +-3.27 rad, velocities +-32.7 rad/s, torques
// +-32.7 N·m (AK80-9 peak 25 N·m), power +-655 W, ratios +-3.27.
struct Quantisation {
  static constexpr float kAngle_rad = 1e-4f;
  static constexpr float kVelocity_rad_s = 1e-3f;
  static constexpr float kTorque_Nm = 1e-3f;
  static constexpr float kPower_W = 0.02f;
  static constexpr float kRatio = 1e-4f;
};

// The float channels, in stored order: per side hip, vel, cmd, meas, power, alpha
// (left then right), then beta, loa.
inline constexpr std::size_t kFloatChannels = 14;
inline constexpr std::array<std::string_view, kFloatChannels> kChannelNames = {
    "left_hip_rad",
    "left_hip_vel_rad_s",
    "left_tau_cmd_Nm",
    "left_tau_meas_Nm",
    "left_power_W",
    "left_alpha",
    "right_hip_rad",
    "right_hip_vel_rad_s",
    "right_tau_cmd_Nm",
    "right_tau_meas_Nm",
    "right_power_W",
    "right_alpha",
    "beta",
    "loa"};

inline constexpr std::uint8_t kChunkCodecVersion = 1;

// Encode samples (at most 65535) into one chunk blob.
std::vector<std::uint8_t> EncodeChunk(std::span<const TelemetrySample> samples);
// Decode a chunk; appends to *out. Throws StorageError (kCorrupt) on a malformed blob.
void DecodeChunk(std::span<const std::uint8_t> blob, std::vector<TelemetrySample>* out);

// What a sample reads back as after the int16 round trip (for tests and previews).
TelemetrySample Quantised(const TelemetrySample& s);

}  // namespace exotune::storage
