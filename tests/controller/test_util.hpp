// Small factories for controller tests (STYLE.md R14).
#pragma once

#include <exotune/controller/controller.hpp>

namespace exotune::controller::testing {

inline constexpr double kDt_s = 0.004;  // 250 Hz

// All three IMUs valid, sampled now, at the given angles; 1 g on the torso axis.
inline ControllerInput MakeInput(double thigh_l, double thigh_r, double torso, std::uint64_t t_us) {
  ControllerInput in;
  in.t_us = t_us;
  for (auto& t : in.thigh) {
    t.valid = true;
    t.t_sample_us = t_us;
    t.accel_normal_mps2 = 0.0;
  }
  in.thigh[0].angle_rad = thigh_l;
  in.thigh[1].angle_rad = thigh_r;
  in.torso.valid = true;
  in.torso.t_sample_us = t_us;
  in.torso.angle_rad = torso;
  in.heel_strike = {0, 0};  // no strikes unless a test gives one
  return in;
}

// A controller at full assistance (LoA 1 reached), 70 kg.
inline Controller MakeAssistingController(const ParamSet& p = ParamSet::Defaults()) {
  ParamSet fast = p;
  fast[ParamId::kOutLoaRateMax] = 1.0;
  Controller c(250.0, fast);
  c.SetBodyMass(70.0);
  c.RequestLoa(1.0, 1.0);
  return c;
}

}  // namespace exotune::controller::testing
