#include "exotune/device/imu_driver.hpp"

#include <algorithm>
#include <cmath>

namespace exotune::device {

Gx5Imu::Gx5Imu(SerialPort* port, std::string name, ImuDriverOptions options)
    : port_(port),
      stream_(port, options.packet_timeout),
      name_(std::move(name)),
      options_(options) {}

Status Gx5Imu::Configure(const Gx5StreamConfig& config, std::chrono::milliseconds per_command,
                         std::string* failed_step, Gx5StartupInfo* info) {
  return ConfigureGx5(stream_, config, per_command, failed_step, info);
}

void Gx5Imu::OnPacket(const mip::Packet& p, std::uint64_t now_us) {
  mip::ImuData d;
  if (!mip::ExtractImuData(p, &d)) return;
  ++counters_.packets;
  if (p.descriptor_set == mip::kSensorDataSet) {
    if (!d.accel_g || !d.gyro_rad_s) return;
    accel_ = {double{d.accel_g->x} * kStandardGravity_mps2,
              double{d.accel_g->y} * kStandardGravity_mps2,
              double{d.accel_g->z} * kStandardGravity_mps2};
    gyro_ = {double{d.gyro_rad_s->x}, double{d.gyro_rad_s->y}, double{d.gyro_rad_s->z}};
    sensor_has_time_ = d.sensor_time.has_value();
    sensor_t_s_ = d.sensor_time ? d.sensor_time->tow_s : 0.0;
    sensor_week_ = d.sensor_time ? d.sensor_time->week : 0;
    have_sensor_ = true;
    return;
  }
  if (p.descriptor_set != mip::kFilterDataSet || !d.filter_euler) return;
  if (!have_sensor_) {
    ++counters_.unpaired;
    return;
  }
  have_sensor_ = false;
  // Both stamped: they must be the same instant, or the pair mixes two samples.
  if (sensor_has_time_ && d.filter_time &&
      (d.filter_time->week != sensor_week_ ||
       std::abs(d.filter_time->tow_s - sensor_t_s_) > options_.max_pair_skew_s)) {
    ++counters_.mismatched;
    return;
  }
  const double t_device = d.filter_time ? d.filter_time->tow_s : sensor_t_s_;
  const std::uint16_t week = d.filter_time ? d.filter_time->week : sensor_week_;
  // Time goes forward (GPS week, then time of week, so a week rollover is forward): an
  // older or repeated sample is not used.
  if ((d.filter_time || sensor_has_time_) && latest_.seq > 0 &&
      (week < latest_week_ || (week == latest_week_ && !(t_device > latest_.t_device_s)))) {
    ++counters_.out_of_order;
    return;
  }
  latest_week_ = week;
  ImuSample s;
  s.seq = latest_.seq + 1;
  s.t_host_us = now_us;
  s.t_device_s = t_device;
  s.accel_mps2 = accel_;
  s.gyro_rad_s = gyro_;
  s.roll_rad = double{d.filter_euler->roll_rad};
  s.pitch_rad = double{d.filter_euler->pitch_rad};
  s.yaw_rad = double{d.filter_euler->yaw_rad};
  s.euler_valid = d.filter_euler->valid;
  s.filter_state = d.filter_status ? d.filter_status->filter_state : 0;
  const bool same = latest_.seq > 0 && s.pitch_rad == latest_.pitch_rad &&
                    s.roll_rad == latest_.roll_rad && s.accel_mps2 == latest_.accel_mps2 &&
                    s.gyro_rad_s == latest_.gyro_rad_s && s.t_device_s > latest_.t_device_s;
  identical_ = same ? identical_ + 1 : 0;
  latest_ = s;
  ++counters_.samples;
}

int Gx5Imu::Poll(std::uint64_t now_us, Status* status) {
  const std::uint64_t before = counters_.samples;
  Status last = Status::Ok();
  for (int n = 0; n < 16; ++n) {  // bounded: a babbling port cannot hold the loop
    const Status s = stream_.Pump(Deadline::Now());
    mip::Event ev;
    while (stream_.Next(&ev)) {
      if (ev.kind == mip::Event::Kind::kPacket) OnPacket(ev.packet, now_us);
    }
    if (s.code == StatusCode::kTimeout) break;
    if (!s.ok()) {
      last = s;
      ++counters_.read_errors;
      if (s.code == StatusCode::kClosed || s.code == StatusCode::kIoError) port_lost_ = true;
      break;
    }
  }
  const auto& st = stream_.stats();
  counters_.rejected_stretches = st.rejected_stretches;
  counters_.bad_checksums = st.bad_checksums;
  counters_.bad_fields = st.bad_fields;
  if (status) *status = last;
  return static_cast<int>(counters_.samples - before);
}

double SegmentAngle(const ImuSample& s, const ImuMounting& m) {
  return m.sign * s.pitch_rad - m.offset_rad;
}

double NormalSpecificForce(const ImuSample& s, const ImuMounting& m) {
  // The IMU's pitch axis is tilted by delta against the segment's; de-rotate x.
  const double delta = m.sign * m.offset_rad;
  return std::cos(delta) * s.accel_mps2[0] + std::sin(delta) * s.accel_mps2[2];
}

double VerticalSpecificForce(const ImuSample& s) {
  // Up component of the specific force: minus the down row of the body-to-NED rotation
  // (3-2-1 Euler; yaw does not matter) applied to the measured vector.
  const double sr = std::sin(s.roll_rad), cr = std::cos(s.roll_rad);
  const double sp = std::sin(s.pitch_rad), cp = std::cos(s.pitch_rad);
  return sp * s.accel_mps2[0] - sr * cp * s.accel_mps2[1] - cr * cp * s.accel_mps2[2];
}

void StandingCalibrator::Reset() {
  n_ = 0;
  sum_ = min_ = max_ = 0.0;
  moved_ = invalid_ = false;
}

void StandingCalibrator::Add(const ImuSample& s, double sign) {
  if (!s.orientation_ok() || !std::isfinite(s.pitch_rad)) {
    invalid_ = true;
    return;
  }
  const double a = sign * s.pitch_rad;
  const double rate =
      std::sqrt(s.gyro_rad_s[0] * s.gyro_rad_s[0] + s.gyro_rad_s[1] * s.gyro_rad_s[1] +
                s.gyro_rad_s[2] * s.gyro_rad_s[2]);
  if (rate > limits_.max_rate_rad_s) moved_ = true;
  if (n_ == 0) {
    min_ = max_ = a;
  } else {
    min_ = std::min(min_, a);
    max_ = std::max(max_, a);
  }
  sum_ += a;
  ++n_;
}

bool StandingCalibrator::Result(double reference_rad, double* offset_rad, const char** why) const {
  if (invalid_) {
    *why = "the IMU's orientation was invalid during calibration";
    return false;
  }
  if (n_ < limits_.min_samples) {
    *why = "too few samples during calibration";
    return false;
  }
  if (moved_ || max_ - min_ > limits_.max_spread_rad) {
    *why = "the wearer moved during calibration (stand still)";
    return false;
  }
  *offset_rad = sum_ / n_ - reference_rad;
  return true;
}

}  // namespace exotune::device
