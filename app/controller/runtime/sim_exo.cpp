#include "runtime/sim_exo.hpp"

#include <algorithm>
#include <cmath>

namespace exotune::runtime {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.80665;

double Transient(double since_s, double amplitude) {
  if (since_s < 0.0 || since_s > 0.12) return 0.0;
  return amplitude * std::exp(-since_s / 0.010) * std::sin(2.0 * kPi * 30.0 * since_s);
}

}  // namespace

SimExoskeleton::SimExoskeleton(Scenario scenario, const device::ak80::FirmwareProfile& profile,
                               const SimExoConfig& config)
    : scenario_(std::move(scenario)),
      cfg_(config),
      profile_(&profile),
      rng_(scenario_.seed() * 7919 + 17) {
  host_ = bus_.Connect();
  for (std::size_t i = 0; i < 2; ++i) {
    device::sim::SimAk80Config mc;
    mc.motor_id = cfg_.motor_ids[i];
    motors_[i] = std::make_unique<device::sim::SimAk80>(bus_.Connect(), profile, mc);
    motors_[i]->prescribed = true;
  }
  for (auto& p : ports_) {
    p = std::make_unique<device::sim::SimImuPort>();
    p->device().imu_base_rate_hz = cfg_.imu_base_rate_hz;
    p->device().filter_base_rate_hz = cfg_.filter_base_rate_hz;
  }
  scheduled_ = scenario_.faults();
  std::stable_sort(
      scheduled_.begin(), scheduled_.end(),
      [](const ScheduledFault& a, const ScheduledFault& b) { return a.at_s < b.at_s; });
  injected_.reserve(16);
  active_.reserve(32);
}

double SimExoskeleton::Gauss() {
  auto next = [this] {
    rng_ ^= rng_ >> 12;
    rng_ ^= rng_ << 25;
    rng_ ^= rng_ >> 27;
    return rng_ * 2685821657736338717ull;
  };
  const double u1 = (double(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = (double(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

void SimExoskeleton::Inject(const ScheduledFault& f) {
  std::lock_guard<std::mutex> l(inject_mu_);
  injected_.push_back(f);
}

void SimExoskeleton::SendControllerError(std::uint32_t id, std::uint8_t data1) {
  // Connected at the first use: an endpoint queues every frame on the bus (bounded).
  if (!controller_) controller_ = bus_.Connect();
  device::CanFrame e;
  e.error = true;
  e.id = id;
  e.dlc = 8;
  e.data[1] = data1;
  controller_->Send(e, device::Deadline::Now());
}

void SimExoskeleton::SetFault(const ScheduledFault& f, bool on) {
  const auto t = std::size_t(f.target);
  const int d = on ? 1 : -1;
  switch (f.kind) {
    case FaultKind::kImuDropout:
      imu_dropout_[t] += d;
      break;
    case FaultKind::kImuCorrupt:
      imu_corrupt_[t] += d;
      if (on) imu_corrupt_every_[t] = std::max(1, f.code);
      break;
    case FaultKind::kImuStuck:
      imu_stuck_[t] += d;
      break;
    case FaultKind::kImuLost:
      ports_[t]->SetLost(on);
      break;
    case FaultKind::kImuFilterInvalid: {
      std::lock_guard<std::mutex> l(ports_[t]->mutex());
      ports_[t]->device().filter_state = on ? 1 : 2;
      break;
    }
    case FaultKind::kCanReplyLoss:
      motors_[t]->mute = on;
      break;
    case FaultKind::kMotorOverTemp:
      if (on) {
        motors_[t]->forced_temperature_C = 95.0;
      } else {
        motors_[t]->forced_temperature_C.reset();
      }
      break;
    case FaultKind::kMotorError:
      if (on) {
        motors_[t]->forced_error = static_cast<std::uint8_t>(f.code);
      } else {
        motors_[t]->forced_error.reset();
      }
      break;
    case FaultKind::kCanDown:
      bus_.SetDown(on);
      break;
    case FaultKind::kCanPassive: {
      // What the kernel sends on a state change (linux/can/error.h): CAN_ERR_CRTL with
      // CAN_ERR_CRTL_TX_PASSIVE going down, CAN_ERR_CRTL_ACTIVE coming back.
      can_passive_ += d;
      if ((on && can_passive_ == 1) || (!on && can_passive_ == 0))
        SendControllerError(0x004, on ? 0x20 : 0x40);  // CAN_ERR_CRTL: TX_PASSIVE, ACTIVE
      break;
    }
    case FaultKind::kCanBusOff:
      // The kernel reports CAN_ERR_BUSOFF and then takes no part on the bus; a restart
      // (restart-ms, or ip link down/up) is reported as CAN_ERR_RESTARTED.
      can_bus_off_ += d;
      if (on && can_bus_off_ == 1) {
        SendControllerError(0x040, 0);  // CAN_ERR_BUSOFF
        bus_.SetBusOff(true);
      } else if (!on && can_bus_off_ == 0) {
        bus_.SetBusOff(false);
        SendControllerError(0x100, 0);  // CAN_ERR_RESTARTED
      }
      break;
    case FaultKind::kCanReplyCorrupt:
      motors_[t]->corrupt_every = on ? std::max(1, f.code) : 0;
      break;
    case FaultKind::kCanStranger:
      stranger_on_ += d;
      if (on) stranger_id_ = f.code;
      if (!stranger_) stranger_ = bus_.Connect();
      break;
  }
}

void SimExoskeleton::ApplyFaults(double t_s) {
  while (next_scheduled_ < scheduled_.size() && scheduled_[next_scheduled_].at_s <= t_s) {
    const ScheduledFault& f = scheduled_[next_scheduled_++];
    active_.push_back({f, f.at_s + f.duration_s});
  }
  if (inject_mu_.try_lock()) {  // never wait for an injecting thread
    for (const ScheduledFault& f : injected_) active_.push_back({f, t_s + f.duration_s});
    injected_.clear();
    inject_mu_.unlock();
  }
  active_mask_ = 0;
  for (auto it = active_.begin(); it != active_.end();) {
    if (!it->applied) {
      SetFault(it->f, true);
      it->applied = true;
    }
    if (t_s >= it->until_s) {
      SetFault(it->f, false);
      it = active_.erase(it);
      continue;
    }
    active_mask_ |= 1u << static_cast<unsigned>(it->f.kind);
    ++it;
  }
}

device::sim::ImuTruth SimExoskeleton::ImuAt(int i, double t_s, const BodyState& b) {
  device::sim::ImuTruth tr;
  tr.t_s = t_s;
  const double n = cfg_.noise ? 1.0 : 0.0;
  const double delta = cfg_.mount_error_rad[std::size_t(i)];
  if (i < 2) {
    const auto s = std::size_t(i);
    const double th = b.thigh_rad[s], w = b.thigh_vel_rad_s[s], a = b.thigh_acc_rad_s2[s];
    const double r = cfg_.thigh_imu_radius_m;
    const double fx = r * a + kG * std::sin(th) +
                      Transient(b.since_strike_s[s], b.strike_thigh_mps2) +
                      n * cfg_.accel_noise_mps2 * Gauss();
    const double fz = -kG * std::cos(th) - r * w * w;
    tr.accel_mps2 = {std::cos(delta) * fx - std::sin(delta) * fz, 0.0,
                     std::sin(delta) * fx + std::cos(delta) * fz};
    tr.gyro_rad_s = {0.0, w + n * cfg_.gyro_noise_rad_s * Gauss(), 0.0};
    tr.pitch_rad = th + delta + n * cfg_.angle_noise_rad * Gauss();
  } else {
    const double since = std::min(b.since_strike_s[0], b.since_strike_s[1]);
    const double up =
        kG + Transient(since, b.strike_pelvis_mps2) + n * 0.5 * cfg_.accel_noise_mps2 * Gauss();
    const double p = -b.torso_rad + delta + n * cfg_.angle_noise_rad * Gauss();
    tr.accel_mps2 = {up * std::sin(p), 0.0, -up * std::cos(p)};
    tr.gyro_rad_s = {0.0, -b.torso_vel_rad_s + n * cfg_.gyro_noise_rad_s * Gauss(), 0.0};
    tr.pitch_rad = p;
  }
  return tr;
}

void SimExoskeleton::StreamImus(double t_s) {
  const double rate = cfg_.imu_rate_hz;
  auto sample_time = [&](std::uint64_t k) { return (double(k) + cfg_.imu_phase) / rate; };
  // After a stall, stream at most the last 8 samples (a real tty would have them all, but
  // older ones are of no use to the loop).
  while (sample_time(next_sample_ + 8) <= t_s) ++next_sample_;
  while (sample_time(next_sample_) <= t_s) {
    const double ts = sample_time(next_sample_++);
    const BodyState b = scenario_.At(ts);
    for (int i = 0; i < 3; ++i) {
      const auto s = std::size_t(i);
      if (imu_dropout_[s] > 0) continue;
      device::sim::ImuTruth tr;
      if (imu_stuck_[s] > 0) {
        tr = last_truth_[s];
        tr.t_s = ts;
      } else {
        tr = ImuAt(i, ts, b);
        last_truth_[s] = tr;
      }
      ports_[s]->Stream(tr, imu_corrupt_[s] > 0 &&
                                (next_sample_ - 1) % std::uint64_t(imu_corrupt_every_[s]) == 0);
    }
  }
}

void SimExoskeleton::Advance(std::uint64_t now_us) {
  if (!started_) {
    started_ = true;
    t0_us_ = last_us_ = now_us;
  }
  if (now_us < last_us_) now_us = last_us_;
  const double dt = double(now_us - last_us_) * 1e-6;
  last_us_ = now_us;
  t_s_ = double(now_us - t0_us_) * 1e-6;
  ApplyFaults(t_s_);
  const BodyState b = scenario_.At(t_s_);
  for (std::size_t i = 0; i < 2; ++i) {
    auto& m = *motors_[i];
    m.prescribed_position_rad = cfg_.motor_sign[i] * b.hip_rad[i];
    m.prescribed_velocity_rad_s = cfg_.motor_sign[i] * b.hip_vel_rad_s[i];
    m.Step(dt > 0.0 ? dt : 1e-6);
  }
  if (stranger_on_ > 0) {
    // Another node answering as motor stranger_id_: a well-formed reply, once a tick.
    device::ak80::MitReply r;
    r.motor_id = static_cast<std::uint8_t>(stranger_id_);
    r.temperature_C = 30.0;
    r.error_code = 0;
    if (const auto f = device::ak80::EncodeReply(*profile_, r, 0x000, 8))
      stranger_->Send(*f, device::Deadline::Now());
  }
  StreamImus(t_s_);
  SimTruth tr;
  tr.t_s = t_s_;
  tr.segment = b.segment;
  const double mass = scenario_.mass_kg();
  for (std::size_t i = 0; i < 2; ++i) {
    tr.hip_rad[i] = b.hip_rad[i];
    tr.hip_vel_rad_s[i] = b.hip_vel_rad_s[i];
    tr.normative_moment_Nm[i] = b.moment_Nm_per_kg[i] * mass;
    tr.exo_torque_Nm[i] = cfg_.motor_sign[i] * motors_[i]->torque_Nm();
    tr.bio_moment_Nm[i] = tr.normative_moment_Nm[i] - tr.exo_torque_Nm[i];
    tr.motor_temp_C[i] = motors_[i]->temperature_C();
  }
  tr.active_faults = active_mask_;
  moments_.present = true;
  moments_.normative_moment_Nm = tr.normative_moment_Nm;
  moments_.bio_moment_Nm = tr.bio_moment_Nm;
  std::lock_guard<std::mutex> l(truth_mu_);
  truth_ = tr;
}

std::uint64_t SimExoskeleton::next_sample_due_us() const {
  if (!started_) return 0;
  const double s = (double(next_sample_) + cfg_.imu_phase) / cfg_.imu_rate_hz;
  return t0_us_ + static_cast<std::uint64_t>(std::ceil(s * 1e6));
}

SimTruth SimExoskeleton::truth() const {
  std::lock_guard<std::mutex> l(truth_mu_);
  return truth_;
}

}  // namespace exotune::runtime
