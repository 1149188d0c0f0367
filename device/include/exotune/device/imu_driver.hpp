// A MicroStrain 3DM-GX5 as the loop sees it: samples assembled from the sensor (0x80)
// and filter (0x82) packets, health counters, a stuck-sensor detector, and the pure
// geometry that turns a sample into a segment angle and the accelerations the law needs.
//
// Lifecycle (STYLE.md R9): Configure() runs the GX5 start-up sequence (ping, idle,
// formats, streams, resume; ACK/NACK with timeouts) and may block and fail: it is setup
// code, run before the loop. Afterwards Poll() is called every tick; it never blocks.
//
// Sensor frame (MIP, NED-like): x forward, y right, z down. The accelerometer measures
// specific force, so at rest and level it reads (0, 0, -1) g. Pitch is positive nose
// (x) up. The IMU is mounted with x along the segment's anterior normal:
//   thigh: z along the thigh toward the knee; pitch = thigh angle (knee ahead positive)
//   torso: z along the trunk toward the pelvis; pitch = -(forward lean)
// plus a mounting error of a few degrees, which calibration during quiet standing
// removes (DESIGN.md section 5).
//
// Thread safety: none; the loop thread owns a Gx5Imu.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <string>

#include "exotune/device/mip_stream.hpp"
#include "exotune/device/serial_port.hpp"

namespace exotune::device {

inline constexpr double kStandardGravity_mps2 = 9.80665;

// One assembled sample.
struct ImuSample {
  std::uint64_t seq = 0;               // increments with every new sample (0: none yet)
  std::uint64_t t_host_us = 0;         // host time it was parsed
  double t_device_s = 0.0;             // the device's time stamp (filter packet, GPS TOW)
  std::array<double, 3> accel_mps2{};  // specific force, sensor frame
  std::array<double, 3> gyro_rad_s{};
  double roll_rad = 0.0, pitch_rad = 0.0, yaw_rad = 0.0;
  bool euler_valid = false;        // the filter's valid flag for the Euler angles
  std::uint16_t filter_state = 0;  // 2 = running, solution valid
  bool orientation_ok() const { return euler_valid && filter_state == 2; }
};

struct ImuCounters {
  std::uint64_t packets = 0;             // valid packets
  std::uint64_t samples = 0;             // samples assembled
  std::uint64_t rejected_stretches = 0;  // bad checksum, bad fields, truncated, noise
  std::uint64_t bad_checksums = 0;
  std::uint64_t bad_fields = 0;
  std::uint64_t unpaired = 0;  // a filter packet without its sensor packet
  // Discarded, not used: a sample whose device time stamp is not after the last one's
  // (a packet repeated or delivered out of order), and a filter packet whose time stamp
  // is not its sensor packet's (the two come from different instants).
  std::uint64_t out_of_order = 0;
  std::uint64_t mismatched = 0;
  std::uint64_t read_errors = 0;
};

struct ImuDriverOptions {
  // Consecutive samples with bit-identical angle, acceleration and gyro (while the device
  // time stamp advances) after which the sensor counts as stuck. A live MEMS sensor
  // never repeats its float32 readings exactly for long; 50 samples is 0.2 s at 250 Hz.
  int stuck_samples = 50;
  std::chrono::microseconds packet_timeout{100'000};
  // A filter packet belongs to the sensor packet before it when their device time
  // stamps differ by at most this much [s]. Half a sample period at 1 kHz: the two are
  // stamped with the same instant, and the next instant is at least 1 ms away.
  double max_pair_skew_s = 0.0005;
};

class Gx5Imu {
 public:
  // `port` must outlive this object; `name` appears in messages ("left thigh").
  Gx5Imu(SerialPort* port, std::string name, ImuDriverOptions options = {});

  // Setup (may block up to ~9 x per_command): the GX5 start-up sequence (ConfigureGx5).
  // On failure *failed_step names the step that failed. `info`: the base rates read and
  // the decimations sent.
  Status Configure(const Gx5StreamConfig& config, std::chrono::milliseconds per_command,
                   std::string* failed_step, Gx5StartupInfo* info = nullptr);

  // Every tick: reads what is waiting on the port (never waits), parses it, assembles
  // samples. Returns the number of new samples (the latest is kept). kClosed/kIoError
  // when the port failed (latched in port_lost()).
  int Poll(std::uint64_t now_us, Status* status = nullptr);

  const ImuSample& latest() const { return latest_; }
  const ImuCounters& counters() const { return counters_; }
  bool port_lost() const { return port_lost_; }
  bool stuck() const { return identical_ >= options_.stuck_samples; }
  const std::string& name() const { return name_; }

 private:
  void OnPacket(const mip::Packet& p, std::uint64_t now_us);

  SerialPort* port_;
  MipStream stream_;
  std::string name_;
  ImuDriverOptions options_;
  ImuSample latest_{};
  // The sensor packet waiting for its filter packet.
  bool have_sensor_ = false;
  double sensor_t_s_ = 0.0;
  bool sensor_has_time_ = false;
  std::uint16_t sensor_week_ = 0;
  std::uint16_t latest_week_ = 0;
  std::array<double, 3> accel_{}, gyro_{};
  ImuCounters counters_{};
  std::uint64_t last_rejected_ = 0;
  int identical_ = 0;
  bool port_lost_ = false;
};

// --- Geometry (pure) ---------------------------------------------------------------

// How one IMU sits on its segment.
struct ImuMounting {
  // segment angle = sign * pitch - offset: +1 for a thigh IMU, -1 for the torso IMU
  // (its pitch is minus the forward lean).
  double sign = 1.0;
  // Calibrated mounting offset [rad]: sign * pitch at the reference posture minus the
  // reference angle. The IMU's pitch axis is tilted by this against the segment.
  double offset_rad = 0.0;
};

// The segment's angle from the vertical [rad].
double SegmentAngle(const ImuSample& s, const ImuMounting& m);
// Specific force along the segment's anterior normal [m/s^2] (the thigh IMU's heel-
// strike channel), the IMU's x axis de-rotated by the calibrated mounting offset.
double NormalSpecificForce(const ImuSample& s, const ImuMounting& m);
// Specific force along the world vertical, up positive [m/s^2] (about 9.81 at rest):
// the torso IMU's landing channel. Uses the filter's roll and pitch.
double VerticalSpecificForce(const ImuSample& s);

// Zeroes the mounting offsets during a few seconds of quiet standing: averages
// sign * pitch, and refuses if the wearer moved (gyro above `max_rate_rad_s`, or the
// angle's spread above `max_spread_rad`) or the orientation was invalid.
class StandingCalibrator {
 public:
  struct Limits {
    double max_rate_rad_s = 0.3;
    double max_spread_rad = 0.035;  // 2 degrees peak to peak
    int min_samples = 100;
  };
  StandingCalibrator() : StandingCalibrator(Limits{}) {}
  explicit StandingCalibrator(Limits limits) : limits_(limits) {}
  void Reset();
  void Add(const ImuSample& s, double sign);
  // The offset for reference angle `reference_rad`, or false with *why set.
  bool Result(double reference_rad, double* offset_rad, const char** why) const;
  int samples() const { return n_; }

 private:
  Limits limits_;
  int n_ = 0;
  double sum_ = 0.0, min_ = 0.0, max_ = 0.0;
  bool moved_ = false, invalid_ = false;
};

}  // namespace exotune::device
