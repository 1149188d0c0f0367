// The control law of DESIGN.md section 3, one tick at a time.
//
// Order of a tick: supervise inputs -> hip angles and filtered velocities -> basis
// layer (springs, sigmoids) -> heel-strike detector and descent certainty alpha ->
// gait/STS blend beta and the quiet-standing reset -> task-context torque -> level of
// assistance and body mass -> 5 Hz filter -> clamp -> fault ramp -> slew limit ->
// finite guard.
#include "exotune/controller/controller.hpp"

#include <algorithm>
#include <cmath>

namespace exotune::controller {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;
constexpr double kMinDt_s = 1e-4;
constexpr double kMaxDt_s = 0.1;

bool Finite(double x) { return std::isfinite(x); }

}  // namespace

double Sigmoid(double x, double w, double phi) noexcept {
  // 1 / (1 + exp(z)) with z = -w x + phi, evaluated so exp never overflows.
  const double z = -w * x + phi;
  if (z > 0.0) {
    const double e = std::exp(-z);
    return e / (1.0 + e);
  }
  return 1.0 / (1.0 + std::exp(z));
}

Controller::Controller(double rate_hz, const ParamSet& params)
    : rate_hz_(rate_hz > 0.0 && std::isfinite(rate_hz) ? rate_hz : kDefaultRateHz),
      params_(ValidateSet(params).ok() ? params : ParamSet::Defaults()) {
  UpdateDerived(true);
}

SetValidation Controller::SetParams(const ParamSet& params) {
  const auto v = ValidateSet(params);
  if (!v.ok()) return v;
  const bool filters_changed =
      params[ParamId::kOutVelCutoff] != params_[ParamId::kOutVelCutoff] ||
      params[ParamId::kOutTorqueCutoff] != params_[ParamId::kOutTorqueCutoff] ||
      params[ParamId::kHsHighPass] != params_[ParamId::kHsHighPass];
  params_ = params;
  loa_rate_ = std::min(loa_rate_, params_[ParamId::kOutLoaRateMax]);
  UpdateDerived(filters_changed);
  return v;
}

void Controller::UpdateDerived(bool filters_changed) {
  if (!filters_changed) return;
  // Cut-offs above Nyquist (possible at low loop rates) are capped just below it.
  const double nyq = 0.49 * rate_hz_;
  vel_lp_ = ButterworthLowPass(std::min(params_[ParamId::kOutVelCutoff], nyq), rate_hz_);
  torque_lp_ = ButterworthLowPass(std::min(params_[ParamId::kOutTorqueCutoff], nyq), rate_hz_);
  hs_hp_alpha_ = 1.0 - std::exp(-kTwoPi * params_[ParamId::kHsHighPass] / rate_hz_);
}

bool Controller::SetBodyMass(double kg) {
  if (!(kg > 20.0 && kg < 250.0)) return false;
  mass_kg_ = kg;
  return true;
}

LoaRequestResult Controller::RequestLoa(double target, double rate_per_s) {
  LoaRequestResult r;
  r.target = loa_target_;
  r.rate_per_s = loa_rate_;
  if (fault_ != Fault::kNone || !Finite(target) || !Finite(rate_per_s) || !(rate_per_s > 0.0)) {
    r.refused = true;
    return r;
  }
  const double t = std::clamp(target, 0.0, 1.0);
  const double max_rate = params_[ParamId::kOutLoaRateMax];
  const double rate = std::min(rate_per_s, max_rate);
  r.target_clamped = t != target;
  r.rate_clamped = rate != rate_per_s;
  loa_limit_ = r.target_clamped ? Fault::kLimitLoaTarget
               : r.rate_clamped ? Fault::kLimitLoaRate
                                : Fault::kNone;
  loa_target_ = r.target = t;
  loa_rate_ = r.rate_per_s = rate;
  return r;
}

void Controller::Latch(Fault f) {
  // An emergency stop does not ramp: the next command is zero torque, whatever
  // else is latched already.
  if (f == Fault::kEstop) fault_gain_ = 0.0;
  if (fault_ == Fault::kNone && IsLatching(f)) {
    fault_ = f;
    loa_target_ = 0.0;
  }
}

void Controller::RaiseFault(Fault f) { Latch(f); }

void Controller::ClearFault() {
  if (fault_ == Fault::kNone) return;
  fault_ = Fault::kNone;
  fault_gain_ = 1.0;
  // Assistance restarts from zero: it never jumps back to where it was.
  loa_ = 0.0;
  loa_target_ = 0.0;
  for (auto& f : torque_filter_) f.Reset();
  tau_scaled_hold_Nm_ = {0.0, 0.0};
  seeded_ = false;
}

void Controller::Reset() {
  const Fault keep = fault_;
  const double gain = fault_gain_;
  const ParamSet p = params_;
  const double m = mass_kg_;
  const double r = rate_hz_;
  *this = Controller(r, p);
  mass_kg_ = m;
  fault_ = keep;
  fault_gain_ = gain;
}

ControllerOutput Controller::Tick(const ControllerInput& in, double dt_s) noexcept {
  const ParamSet& p = params_;
  ControllerOutput out = last_;

  // --- Supervision -------------------------------------------------------------------
  if (!(dt_s >= kMinDt_s && dt_s <= kMaxDt_s)) {
    Latch(Fault::kBadTimeStep);
    dt_s = 1.0 / rate_hz_;
  }
  if (in.estop) Latch(Fault::kEstop);
  for (Side s : kSides) {
    const auto& t = in.thigh[Idx(s)];
    if (!t.valid) continue;
    if (!Finite(t.angle_rad) || !Finite(t.accel_normal_mps2)) {
      Latch(Fault::kNonFiniteInput);
      continue;
    }
    if (std::abs(t.angle_rad) > kSensorAngleMax_rad ||
        std::abs(t.accel_normal_mps2) > kSensorAccelMax_mps2) {
      Latch(Fault::kInputOutOfRange);
      continue;
    }
    thigh_last_[Idx(s)] = t;
    have_thigh_[Idx(s)] = true;
  }
  if (in.torso.valid) {
    if (!Finite(in.torso.angle_rad) || !Finite(in.torso.accel_vertical_mps2)) {
      Latch(Fault::kNonFiniteInput);
    } else if (std::abs(in.torso.angle_rad) > kSensorAngleMax_rad ||
               std::abs(in.torso.accel_vertical_mps2) > kSensorAccelMax_mps2) {
      Latch(Fault::kInputOutOfRange);
    } else {
      torso_last_ = in.torso;
      have_torso_ = true;
    }
  }
  for (double v : in.hip_vel_rad_s) {
    if (std::isinf(v)) {
      Latch(Fault::kNonFiniteInput);
    } else if (std::abs(v) > kSensorHipVelMax_rad_s) {  // NaN: not given
      Latch(Fault::kInputOutOfRange);
    }
  }
  const auto stale_us = static_cast<std::uint64_t>(p[ParamId::kSafetyStaleTimeout] * 1e6);
  auto is_stale = [&](bool have, std::uint64_t t_sample_us) {
    return !have || (in.t_us > t_sample_us && in.t_us - t_sample_us > stale_us);
  };
  if (is_stale(have_thigh_[0], thigh_last_[0].t_sample_us)) Latch(Fault::kImuStaleLeft);
  if (is_stale(have_thigh_[1], thigh_last_[1].t_sample_us)) Latch(Fault::kImuStaleRight);
  if (is_stale(have_torso_, torso_last_.t_sample_us)) Latch(Fault::kImuStaleTorso);

  // --- The law (frozen at its last value while a fault is latched) --------------------
  if (fault_ == Fault::kNone) {
    const double torso = torso_last_.angle_rad;
    const std::array<double, 2> thigh = {thigh_last_[0].angle_rad, thigh_last_[1].angle_rad};
    const std::array<double, 2> hip = {thigh[0] + torso, thigh[1] + torso};
    const double diff = thigh[0] - thigh[1];
    if (!seeded_) {
      hip_prev_rad_ = hip;
      diff_prev_rad_ = diff;
      hip_raw_vel_ = {0.0, 0.0};
      hip_gap_s_ = {0.0, 0.0};
      diff_raw_vel_ = 0.0;
      diff_gap_s_ = 0.0;
      thigh_accel_lp_ = {thigh_last_[0].accel_normal_mps2, thigh_last_[1].accel_normal_mps2};
      torso_accel_lp_ = torso_last_.accel_vertical_mps2;
      since_hs_s_ = {1e9, 1e9};
    }

    // Velocities: own differentiation + 10 Hz Butterworth, unless given. A hip angle
    // changes only when its thigh or the torso delivered a new sample; on a held
    // sample the last derivative is kept and the next one spans the whole gap, so a
    // dropped IMU sample is no velocity glitch.
    const bool new_torso = in.torso.valid;
    std::array<double, 2> vel{};
    for (Side s : kSides) {
      const std::size_t i = Idx(s);
      hip_gap_s_[i] += dt_s;
      if (in.thigh[i].valid || new_torso) {
        hip_raw_vel_[i] = (hip[i] - hip_prev_rad_[i]) / hip_gap_s_[i];
        hip_prev_rad_[i] = hip[i];
        hip_gap_s_[i] = 0.0;
      }
      const double filtered = hip_vel_filter_[i].Step(vel_lp_, hip_raw_vel_[i]);
      vel[i] = std::isnan(in.hip_vel_rad_s[i]) ? filtered : in.hip_vel_rad_s[i];
    }
    diff_gap_s_ += dt_s;
    if (in.thigh[0].valid || in.thigh[1].valid) {
      diff_raw_vel_ = (diff - diff_prev_rad_) / diff_gap_s_;
      diff_prev_rad_ = diff;
      diff_gap_s_ = 0.0;
    }
    const double diff_vel = diff_vel_filter_.Step(vel_lp_, diff_raw_vel_);
    out.theta_diff_rad = diff;
    out.theta_diff_vel_rad_s = diff_vel;

    // Heel-strike detector (documented in README "Heel-strike detector"):
    //  1. each thigh's normal acceleration and the pelvis vertical acceleration are
    //     high-passed (x - first-order low-pass at hs.high_pass);
    //  2. a strike on side s is the rising edge of |thigh spike| > hs.thigh_accel, or
    //     of the pelvis spike > hs.torso_accel (a landing deceleration, the stair-
    //     descent backup) attributed to the leading leg;
    //  3. accepted only on a thigh ahead of the other by hs.min_lead, and not within
    //     hs.refractory of that side's previous strike.
    const double torso_hp = torso_last_.accel_vertical_mps2 - torso_accel_lp_;
    torso_accel_lp_ += hs_hp_alpha_ * torso_hp;
    const bool torso_spike = torso_hp > p[ParamId::kHsTorsoAccel];
    const bool torso_rise = torso_spike && !torso_spike_prev_;
    torso_spike_prev_ = torso_spike;
    std::array<bool, 2> hs{};
    for (Side s : kSides) {
      const std::size_t i = Idx(s);
      const std::size_t o = 1 - i;
      const double hp = thigh_last_[i].accel_normal_mps2 - thigh_accel_lp_[i];
      thigh_accel_lp_[i] += hs_hp_alpha_ * hp;
      const bool spike = std::abs(hp) > p[ParamId::kHsThighAccel];
      const bool rise = spike && !thigh_spike_prev_[i];
      thigh_spike_prev_[i] = spike;
      since_hs_s_[i] += dt_s;
      const double lead = thigh[i] - thigh[o];
      if (in.heel_strike[i] >= 0) {
        hs[i] = in.heel_strike[i] == 1;
      } else {
        const bool leading = lead >= p[ParamId::kHsMinLead];
        hs[i] = (rise || (torso_rise && lead > 0.0)) && leading &&
                since_hs_s_[i] >= p[ParamId::kHsRefractory];
      }
      if (hs[i]) since_hs_s_[i] = 0.0;
    }

    // Descent certainty alpha, set at each heel strike of that side.
    const double th_min = p[ParamId::kDescentThighMin];
    const double th_max = p[ParamId::kDescentThighMax];
    const bool in_range =
        thigh[0] >= th_min && thigh[0] <= th_max && thigh[1] >= th_min && thigh[1] <= th_max;
    for (std::size_t i = 0; i < 2; ++i) {
      if (!hs[i]) continue;
      alpha_[i] =
          in_range ? Sigmoid(std::abs(diff), p[ParamId::kDescentWStep], p[ParamId::kDescentPhiStep])
                   : 0.0;
      alpha_decay_from_[i] = alpha_[i];
    }

    // Gait / sit-to-stand blend beta, smoothed.
    const double seated = p[ParamId::kBlendSeatedThigh];
    double beta_raw = Sigmoid(std::abs(diff), p[ParamId::kBlendWSc], p[ParamId::kBlendPhiSc]) *
                      (std::abs(diff_vel) < p[ParamId::kBlendThighVelDiffMax] ? 1.0 : 0.0);
    if (thigh[0] > seated && thigh[1] > seated) beta_raw = 1.0;
    beta_ = seeded_ ? beta_ + p[ParamId::kBlendEma] * (beta_raw - beta_) : beta_raw;
    out.beta_raw = beta_raw;
    out.beta = beta_;

    // Quiet-standing reset: after reset.t_wait of quiet standing, alpha falls
    // linearly to zero over reset.t_decay.
    if (beta_ >= p[ParamId::kResetQuietBeta]) {
      quiet_time_s_ += dt_s;
    } else {
      quiet_time_s_ = 0.0;
      alpha_decay_from_ = alpha_;
    }
    if (quiet_time_s_ > p[ParamId::kResetTWait]) {
      for (std::size_t i = 0; i < 2; ++i) {
        alpha_[i] =
            std::max(0.0, alpha_[i] - alpha_decay_from_[i] * dt_s / p[ParamId::kResetTDecay]);
      }
    }
    out.quiet_time_s = quiet_time_s_;

    // Basis layer and task context, per side.
    const double lambda = p[ParamId::kDescentLambda];
    for (Side s : kSides) {
      const std::size_t i = Idx(s);
      auto ps = [&](ParamId left) {
        return p.values[static_cast<std::size_t>(left) + i];  // right twin follows left
      };
      SideOutput& so = out.side[i];
      so.hip_rad = hip[i];
      so.hip_vel_rad_s = vel[i];
      // Restoring springs. The paper prints k (theta_ips - theta_eq); with k > 0 that
      // form pushes away from equilibrium, so the restoring form is used here.
      so.tau_ext =
          std::min(0.0, ps(ParamId::kGaitKExtLeft) * (ps(ParamId::kGaitThetaExtEqLeft) - hip[i]));
      so.tau_flex =
          std::max(0.0, ps(ParamId::kGaitKFlexLeft) * (ps(ParamId::kGaitThetaFlexEqLeft) - hip[i]));
      so.eta_ext = Sigmoid(vel[i], p[ParamId::kGaitWExt], p[ParamId::kGaitPhiExt]);
      so.eta_flex = Sigmoid(vel[i], p[ParamId::kGaitWFlex], p[ParamId::kGaitPhiFlex]);
      so.tau_gait = so.eta_ext * so.tau_ext + so.eta_flex * so.tau_flex;
      so.tau_sts = std::min(0.0, -ps(ParamId::kStsKLeft) * thigh[i]);
      so.eta_sts_vel = Sigmoid(vel[i], p[ParamId::kStsWVel], p[ParamId::kStsPhiVel]);
      so.eta_sts_torso =
          Sigmoid(std::max(0.0, torso), p[ParamId::kStsWTorso], p[ParamId::kStsPhiTorso]);
      so.tau_sts_mod = so.tau_sts * so.eta_sts_vel * so.eta_sts_torso;
      so.alpha = alpha_[i];
      so.attenuation = 1.0 - lambda * alpha_[i];
      so.tau_gait_mod = so.attenuation * std::min(0.0, so.tau_gait) + std::max(0.0, so.tau_gait);
      so.tau_act = beta_ * so.tau_sts_mod + (1.0 - beta_) * so.tau_gait_mod;
      so.heel_strike = hs[i];
    }
    seeded_ = true;

    // Level of assistance ramps toward its target (frozen while the console is lost).
    if (!ramp_frozen_) {
      const double step = loa_rate_ * dt_s;
      loa_ += std::clamp(loa_target_ - loa_, -step, step);
    }
    for (std::size_t i = 0; i < 2; ++i) {
      tau_scaled_hold_Nm_[i] = out.side[i].tau_act * mass_kg_ * loa_;
      out.side[i].tau_scaled_Nm = tau_scaled_hold_Nm_[i];
    }
  } else {
    for (auto& so : out.side) so.heel_strike = false;
    fault_gain_ = std::max(0.0, fault_gain_ - dt_s / p[ParamId::kSafetyFaultRamp]);
  }

  // --- Output stage ---------------------------------------------------------------------
  const double limit = p[ParamId::kOutTorqueLimit];
  double slew = p[ParamId::kOutSlewLimit];
  // During a fault the ramp itself bounds the rate, so zero is reached in
  // safety.fault_ramp whatever the slew limit is.
  if (fault_ != Fault::kNone) slew = std::max(slew, limit / p[ParamId::kSafetyFaultRamp]);
  const double max_step = slew * dt_s;
  out.limit = Fault::kNone;
  for (std::size_t i = 0; i < 2; ++i) {
    SideOutput& so = out.side[i];
    so.limit = Fault::kNone;
    double tau = torque_filter_[i].Step(torque_lp_, tau_scaled_hold_Nm_[i]);
    so.tau_filtered_Nm = tau;
    if (tau > limit || tau < -limit) {
      tau = std::clamp(tau, -limit, limit);
      so.limit = Fault::kLimitTorque;
    }
    // The fault ramp scales the clamped torque, so it falls linearly from what the
    // motor actually gets (not from a filtered value far beyond the limit).
    tau *= fault_gain_;
    const double delta = tau - tau_prev_Nm_[i];
    if (delta > max_step || delta < -max_step) {
      tau = tau_prev_Nm_[i] + std::clamp(delta, -max_step, max_step);
      so.limit = Fault::kLimitSlew;
    }
    if (!Finite(tau)) {
      tau = 0.0;
      torque_filter_[i].Reset();
      Latch(Fault::kNonFiniteOutput);
    }
    if (fault_gain_ == 0.0) tau = 0.0;
    so.tau_cmd_Nm = tau;
    tau_prev_Nm_[i] = tau;
    if (out.limit == Fault::kNone) out.limit = so.limit;
  }
  // A clamped assistance request is reported while its ramp is under way.
  if (out.limit == Fault::kNone && loa_ != loa_target_) out.limit = loa_limit_;
  out.loa = loa_;
  out.loa_target = loa_target_;
  out.fault = fault_;
  out.fault_gain = fault_gain_;
  last_ = out;
  return out;
}

}  // namespace exotune::controller
