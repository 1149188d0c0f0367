#include "exotune/device/sim/sim_ak80.hpp"

#include <algorithm>
#include <cmath>

namespace exotune::device::sim {

SimAk80::SimAk80(CanBus* bus, const ak80::FirmwareProfile& profile, const SimAk80Config& config)
    : bus_(bus), profile_(profile), cfg_(config), temp_C_(config.ambient_C) {}

std::uint8_t SimAk80::error_code() const {
  if (forced_error) return *forced_error;
  return over_temp_ ? 1 : 0;
}

double SimAk80::MitTorque() const {
  const double p = position_rad();
  return cmd_.kp * (cmd_.position_rad - p) + cmd_.kd * (cmd_.velocity_rad_s - vel_rad_s_) +
         cmd_.torque_Nm;
}

void SimAk80::Reply() {
  if (mute || quiet_s_ > 0.0) return;
  ak80::MitReply r;
  r.motor_id = static_cast<std::uint8_t>(cfg_.motor_id);
  // Reported position and velocity wrap at the field's range (PROTOCOLS.md 1.4).
  const double span = profile_.position_rad.span();
  r.position_rad = std::remainder(position_rad(), span);
  r.velocity_rad_s =
      std::clamp(vel_rad_s_, profile_.velocity_rad_s.min, profile_.velocity_rad_s.max);
  r.torque_Nm = torque_Nm_;
  r.temperature_C = temperature_C();
  r.error_code = error_code();
  if (auto f = ak80::EncodeReply(profile_, r, cfg_.reply_can_id, cfg_.reply_dlc)) {
    ++replies_;
    if (corrupt_every > 0 && replies_ % std::uint64_t(corrupt_every) == 0) f->dlc = 4;
    bus_->Send(*f, Deadline::Now());
  }
}

void SimAk80::Handle(const CanFrame& f) {
  if (f.error || f.rtr || f.extended || f.id != static_cast<std::uint32_t>(cfg_.motor_id)) return;
  if (quiet_s_ > 0.0) return;  // zeroing: deaf and mute
  if (const auto s = ak80::ClassifySpecial(f)) {
    switch (*s) {
      case ak80::Special::kEnter:
        motor_mode_ = true;
        break;
      case ak80::Special::kExit:
        motor_mode_ = false;
        cmd_ = {};
        break;
      case ak80::Special::kZero:
        zero_rad_ = pos_rad_;
        Reply();
        quiet_s_ = cfg_.zero_quiet_s;
        return;
    }
    Reply();
    return;
  }
  int id = 0;
  ak80::MitCommand c;
  if (ak80::DecodeCommand(profile_, f, &id, &c) != ak80::DecodeError::kNone) return;
  ++commands_;
  // Outside motor mode the firmware ignores commands; it still answers with its state.
  if (motor_mode_) cmd_ = c;
  Reply();
}

void SimAk80::Step(double dt_s) {
  if (!(dt_s > 0.0)) return;
  CanFrame f;
  while (bus_->Receive(&f, Deadline::Now()).ok()) Handle(f);
  quiet_s_ = std::max(0.0, quiet_s_ - dt_s);
  // Torque: the MIT law in motor mode, zero otherwise or on error; limited, lagged.
  const bool fault = error_code() != 0;
  target_Nm_ = motor_mode_ && !fault ? MitTorque() : 0.0;
  target_Nm_ = std::clamp(target_Nm_, -cfg_.peak_torque_Nm, cfg_.peak_torque_Nm);
  const double a = 1.0 - std::exp(-dt_s / cfg_.torque_lag_s);
  torque_Nm_ += a * (target_Nm_ - torque_Nm_);
  if (prescribed) {
    pos_rad_ = prescribed_position_rad;
    vel_rad_s_ = prescribed_velocity_rad_s;
  } else {
    // Joint: J dv/dt = tau_motor + tau_ext - b v (semi-implicit Euler).
    const double acc =
        (torque_Nm_ + external_torque_Nm - cfg_.damping_Nms_rad * vel_rad_s_) / cfg_.inertia_kgm2;
    vel_rad_s_ += acc * dt_s;
    pos_rad_ += vel_rad_s_ * dt_s;
  }
  // Heat.
  const double p_in = cfg_.loss_W_per_Nm2 * torque_Nm_ * torque_Nm_;
  const double p_out = (temp_C_ - cfg_.ambient_C) / cfg_.thermal_resistance_K_W;
  temp_C_ += (p_in - p_out) / cfg_.thermal_capacity_J_K * dt_s;
  const double t = temperature_C();
  if (t > cfg_.over_temp_C) over_temp_ = true;
  if (t < cfg_.over_temp_C - cfg_.over_temp_hysteresis_K) over_temp_ = false;
}

}  // namespace exotune::device::sim
