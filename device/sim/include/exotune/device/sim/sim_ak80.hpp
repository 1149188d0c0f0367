// A simulated T-motor AK80-9 in MIT mode that speaks the real frames on a CanBus:
// it answers every frame addressed to it (enter/exit/zero and commands) with one reply,
// as the real motor does, applies the MIT law with the firmware's field limits, lags
// the torque (first order), heats up (first-order thermal model) and raises its error
// byte. The joint it drives is a 1-DoF inertia with damping plus an external torque.
//
// Thread safety: none; one owner calls Step().
#pragma once

#include <cstdint>
#include <optional>

#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/can_bus.hpp"

namespace exotune::device::sim {

struct SimAk80Config {
  int motor_id = 1;
  std::uint32_t reply_can_id = 0x000;  // arbitration ID of replies ("0X00 + ID")
  int reply_dlc = 8;
  double torque_lag_s = 0.004;   // first-order current-loop/torque lag
  double peak_torque_Nm = 18.0;  // the MIT torque field saturates at +-18
  double inertia_kgm2 = 0.05;    // output-side joint inertia (motor + thigh)
  double damping_Nms_rad = 0.2;
  // Thermal model: C dT/dt = k_loss*tau^2 - (T - T_amb)/R.
  double ambient_C = 25.0;
  double thermal_capacity_J_K = 150.0;
  double thermal_resistance_K_W = 1.2;
  double loss_W_per_Nm2 = 0.5;
  double over_temp_C = 80.0;             // error 1 (over-temperature) above this
  double over_temp_hysteresis_K = 10.0;  // the error clears only this far below over_temp_C
  double zero_quiet_s = 0.5;             // silent after set-zero (PROTOCOLS.md 1.2)
};

class SimAk80 {
 public:
  SimAk80(CanBus* bus, const ak80::FirmwareProfile& profile, const SimAk80Config& config);

  // Answers the frames that arrived, then advances the physics by dt_s.
  void Step(double dt_s);

  // Scripted behaviour and faults.
  double external_torque_Nm = 0.0;  // e.g. the wearer's hip moment
  bool mute = false;                // replies are lost
  // Every corrupt_every-th reply goes out with 4 data bytes, a length no firmware profile
  // accepts, so the host cannot read it (0: none). The others stay valid.
  int corrupt_every = 0;
  std::optional<std::uint8_t> forced_error;  // error byte to report regardless
  // Reported temperature regardless of the thermal model (the over-temperature flag
  // follows it, with the model's threshold and hysteresis).
  std::optional<double> forced_temperature_C;
  // The joint follows a prescribed motion (the wearer moves the hip; the exoskeleton's
  // torque does not change the kinematics, as in the paper's analysis) instead of the
  // inertia-damping model. Position is output-side, before the motor's zero offset.
  bool prescribed = false;
  double prescribed_position_rad = 0.0;
  double prescribed_velocity_rad_s = 0.0;

  bool motor_mode() const { return motor_mode_; }
  double position_rad() const { return pos_rad_ - zero_rad_; }
  double velocity_rad_s() const { return vel_rad_s_; }
  double torque_Nm() const { return torque_Nm_; }  // delivered (after lag and limits)
  double commanded_torque_Nm() const { return target_Nm_; }
  double temperature_C() const { return forced_temperature_C.value_or(temp_C_); }
  std::uint8_t error_code() const;
  std::uint64_t commands_received() const { return commands_; }

 private:
  void Handle(const CanFrame& f);
  void Reply();
  double MitTorque() const;

  CanBus* bus_;
  const ak80::FirmwareProfile& profile_;
  SimAk80Config cfg_;
  bool motor_mode_ = false;
  ak80::MitCommand cmd_{};
  double pos_rad_ = 0.0, vel_rad_s_ = 0.0, zero_rad_ = 0.0;
  double torque_Nm_ = 0.0, target_Nm_ = 0.0;
  double temp_C_;
  double quiet_s_ = 0.0;
  bool over_temp_ = false;
  std::uint64_t commands_ = 0;
  std::uint64_t replies_ = 0;
};

}  // namespace exotune::device::sim
