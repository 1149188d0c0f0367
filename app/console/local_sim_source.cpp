#include "local_sim_source.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>

namespace exotune::console {

using controller::ControllerInput;
using controller::Fault;
using controller::ParamId;
using controller::ParamSet;

namespace {

const controller::NormativeActivity* FindActivity(
    const std::vector<controller::NormativeActivity>& all, std::string_view key) {
  for (const auto& a : all)
    if (a.name.find(key) != std::string::npos && !a.synthetic) return &a;
  return nullptr;
}

std::vector<ControllerInput> Prepare(const controller::NormativeActivity& a, int strides) {
  controller::EvalOptions o;
  o.rate_hz = LocalSimSource::kRateHz;
  o.strides = strides;
  o.warmup_strides = 0;
  return controller::PrepareActivity(a, o).inputs;
}

ControllerInput Mix(const ControllerInput& a, const ControllerInput& b, double w) {
  ControllerInput r = b;
  for (std::size_t s = 0; s < 2; ++s) {
    r.thigh[s].angle_rad = (1 - w) * a.thigh[s].angle_rad + w * b.thigh[s].angle_rad;
    r.thigh[s].accel_normal_mps2 =
        (1 - w) * a.thigh[s].accel_normal_mps2 + w * b.thigh[s].accel_normal_mps2;
  }
  r.torso.angle_rad = (1 - w) * a.torso.angle_rad + w * b.torso.angle_rad;
  r.torso.accel_vertical_mps2 =
      (1 - w) * a.torso.accel_vertical_mps2 + w * b.torso.accel_vertical_mps2;
  return r;
}

}  // namespace

LocalSimSource::LocalSimSource(const std::vector<controller::NormativeActivity>& activities,
                               const controller::ParamSet& params)
    : law_(kRateHz) {
  law_.SetParams(params);
  const struct {
    const char* label;
    const char* key;
    int strides;
  } kCyclic[] = {{"Level walking", "walk_natural", 1},
                 {"Stair ascent", "stair_ascent", 1},
                 {"Stair descent", "stair_descent", 1}};
  for (const auto& c : kCyclic) {
    if (const auto* a = FindActivity(activities, c.key))
      scenarios_.push_back({c.label, Prepare(*a, c.strides)});
  }
  const auto* sts = FindActivity(activities, "sit_to_stand");
  const auto* sit = FindActivity(activities, "stand_to_sit");
  if (sts && sit) {
    Scenario s{"Sit-stand", Prepare(*sit, 1)};
    const auto up = Prepare(*sts, 1);
    s.inputs.insert(s.inputs.end(), up.begin(), up.end());
    scenarios_.push_back(std::move(s));
  }
  if (scenarios_.empty()) {
    // No data: a quiet standing stream keeps the device alive.
    ControllerInput in;
    for (auto& t : in.thigh) t.valid = true;
    in.torso.valid = true;
    scenarios_.push_back({"Standing", std::vector<ControllerInput>(250, in)});
  }
}

std::vector<ui::DeviceInfo> LocalSimSource::Discover() {
  return {{"sim-local", "exo-sim (in this process)", true}};
}

bool LocalSimSource::Select(const std::string& id) {
  selected_ = id == "sim-local";
  return selected_;
}

std::vector<std::string> LocalSimSource::SimActivities() const {
  std::vector<std::string> names;
  for (const auto& s : scenarios_) names.push_back(s.name);
  return names;
}

std::string LocalSimSource::SimActivity() const { return scenarios_[scenario_].name; }

void LocalSimSource::SetSimActivity(const std::string& name) {
  for (std::size_t i = 0; i < scenarios_.size(); ++i) {
    if (scenarios_[i].name != name || i == scenario_) continue;
    prev_scenario_ = scenario_;
    prev_index_ = index_;
    scenario_ = i;
    index_ = 0;
    blend_left_s_ = kBlend_s;
  }
}

void LocalSimSource::InjectFault(Fault f) { law_.RaiseFault(f); }

void LocalSimSource::Send(const DeviceCommand& cmd) {
  inbox_.push_back({t_s_ + kAckDelay_s * 0.5, cmd});
}

ControllerInput LocalSimSource::NextInput() {
  const auto& cur = scenarios_[scenario_].inputs;
  ControllerInput in = cur[index_];
  index_ = (index_ + 1) % cur.size();
  if (blend_left_s_ > 0.0) {
    const auto& prev = scenarios_[prev_scenario_].inputs;
    const ControllerInput& old = prev[prev_index_];
    prev_index_ = (prev_index_ + 1) % prev.size();
    in = Mix(old, in, 1.0 - blend_left_s_ / kBlend_s);
    blend_left_s_ -= 1.0 / kRateHz;
  }
  // Re-stamp: the device clock runs on; the prepared stream loops.
  const auto t_us = static_cast<std::uint64_t>(std::llround(t_s_ * 1e6)) + 1000000;
  in.t_us = t_us;
  for (auto& t : in.thigh) t.t_sample_us = t_us;
  in.torso.t_sample_us = t_us;
  return in;
}

CommandAck LocalSimSource::Execute(const DeviceCommand& cmd) {
  using K = DeviceCommand::Kind;
  CommandAck ack{cmd.request_id, cmd.kind, true, {}};
  auto refuse = [&](std::string why) {
    ack.accepted = false;
    ack.reason = std::move(why);
    return ack;
  };
  const bool faulted = law_.fault() != Fault::kNone;
  switch (cmd.kind) {
    case K::kStart:
      if (faulted) return refuse("a fault is latched: clear it first");
      running_ = true;
      law_.RequestLoa(0.0, law_.params()[ParamId::kOutLoaRateMax]);
      break;
    case K::kStop:
      running_ = false;
      law_.RequestLoa(0.0, law_.params()[ParamId::kOutLoaRateMax]);
      break;
    case K::kEstop:
      running_ = false;
      law_.RaiseFault(Fault::kEstop);
      break;
    case K::kClearFault:
      law_.ClearFault();
      running_ = false;
      break;
    case K::kSetLoa: {
      if (faulted) return refuse("a fault is latched: clear it first");
      if (!running_) return refuse("assistance is not started");
      const auto r = law_.RequestLoa(cmd.loa_target, cmd.rate_per_s);
      if (r.refused) return refuse("not a finite request");
      if (r.rate_clamped) ack.reason = "ramp rate limited to output.loa_rate_max";
      break;
    }
    case K::kSetParams: {
      const auto v = controller::ValidateSet(cmd.params);
      if (!v.ok())
        return refuse(std::string(controller::Spec(v.id).name) + " " +
                      std::string(controller::ToString(v.error)));
      if (running_ || law_.loa() > 0.0) {
        for (std::size_t i = 0; i < controller::kParamCount; ++i) {
          const auto& s = controller::kParamTable[i];
          if (!s.live && cmd.params.values[i] != law_.params().values[i])
            return refuse(std::string(s.name) + " can change only while assistance is stopped");
        }
      }
      law_.SetParams(cmd.params);
      applied_version_ = cmd.version;
      break;
    }
    case K::kCalibrate:
      if (running_ || law_.loa() > 0.0) return refuse("assisting: stop first, then stand still");
      ack.reason = "local simulation: its inputs need no calibration";
      break;
    case K::kSetBodyMass:
      if (!law_.SetBodyMass(cmd.body_mass_kg)) return refuse("body mass outside 20-250 kg");
      break;
  }
  return ack;
}

void LocalSimSource::Tick() {
  const double dt = 1.0 / kRateHz;
  // Commands take effect at a tick boundary.
  while (!inbox_.empty() && inbox_.front().due_s <= t_s_) {
    outbox_.push_back({t_s_ + kAckDelay_s * 0.5, Execute(inbox_.front().cmd)});
    inbox_.pop_front();
  }
  const ControllerInput in = NextInput();
  last_ = law_.Tick(in, dt);
  ui::TelemetrySample s;
  s.t_s = t_s_;
  const double a = dt / (kMotorLag_s + dt);
  for (std::size_t side = 0; side < 2; ++side) {
    const auto& o = last_.side[side];
    // Deterministic measurement noise, about ±0.05 N·m.
    noise_ = noise_ * 6364136223846793005ull + 1442695040888963407ull;
    const double n = (static_cast<double>(noise_ >> 11) / 9007199254740992.0 - 0.5) * 0.1;
    tau_meas_Nm_[side] += a * (o.tau_cmd_Nm - tau_meas_Nm_[side]);
    const bool left = side == 0;
    using C = ui::Channel;
    s[left ? C::kHipLeft : C::kHipRight] = static_cast<float>(o.hip_rad);
    s[left ? C::kVelLeft : C::kVelRight] = static_cast<float>(o.hip_vel_rad_s);
    s[left ? C::kTauCmdLeft : C::kTauCmdRight] = static_cast<float>(o.tau_cmd_Nm);
    s[left ? C::kTauMeasLeft : C::kTauMeasRight] = static_cast<float>(tau_meas_Nm_[side] + n);
    s[left ? C::kPowLeft : C::kPowRight] = static_cast<float>(tau_meas_Nm_[side] * o.hip_vel_rad_s);
    s[left ? C::kAlphaLeft : C::kAlphaRight] = static_cast<float>(o.alpha);
    s.heel_strike[side] = o.heel_strike;
  }
  s[ui::Channel::kBeta] = static_cast<float>(last_.beta);
  s[ui::Channel::kLoa] = static_cast<float>(last_.loa);
  produced_.push_back(s);
  ++tick_;
  t_s_ = static_cast<double>(tick_) / kRateHz;
}

void LocalSimSource::Poll(double now_s, std::vector<ui::TelemetrySample>* telemetry,
                          DeviceStatus* status, std::vector<CommandAck>* acks) {
  if (!selected_) {
    *status = DeviceStatus{};
    return;
  }
  produced_.clear();
  while (t_s_ + 1e-9 < now_s) Tick();
  telemetry->insert(telemetry->end(), produced_.begin(), produced_.end());
  while (!outbox_.empty() && outbox_.front().due_s <= t_s_) {
    acks->push_back(outbox_.front().ack);
    outbox_.pop_front();
  }
  DeviceStatus st;
  st.fault = law_.fault();
  st.limit = last_.limit;
  st.running = running_;
  st.loa = last_.loa;
  st.loa_target = last_.loa_target;
  st.loa_rate_max_per_s = law_.params()[ParamId::kOutLoaRateMax];
  st.applied_version = applied_version_;
  st.applied = law_.params();
  st.body_mass_kg = law_.body_mass_kg();
  st.firmware = "AK80-9 (simulated), MIT frames";
  st.loop_hz = kRateHz;
  st.calibration = ui::DeviceView::Calibration::kDone;
  st.calibration_text = "local simulation: the normative inputs are calibrated";
  st.t_s = t_s_;
  if (st.fault == Fault::kEstop)
    st.state = ui::DeviceState::kEstop;
  else if (st.fault != Fault::kNone)
    st.state = ui::DeviceState::kFault;
  else if (running_ || last_.loa > 0.0)
    st.state = ui::DeviceState::kAssisting;
  else
    st.state = ui::DeviceState::kIdle;
  *status = st;
}

}  // namespace exotune::console
