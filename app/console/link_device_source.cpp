#include "link_device_source.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exotune/link/validation.hpp>
#include <utility>

namespace exotune::console {

using controller::Fault;
using controller::ParamId;

LinkDeviceSource::LinkDeviceSource(const Options& options)
    : opts_(options), client_(std::make_unique<link::LinkClient>(options.client)) {
  estop_thread_ = std::thread([this] { Worker(&estops_); });
  command_thread_ = std::thread([this] { Worker(&commands_); });
}

LinkDeviceSource::~LinkDeviceSource() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  estop_thread_.join();
  command_thread_.join();
}

// [SECTION] Discovery

std::vector<ui::DeviceInfo> LinkDeviceSource::Discover() {
  std::vector<ui::DeviceInfo> out;
  for (const auto& d : client_->Devices()) {
    std::string label =
        d.device_id + ": " +
        (d.alive ? std::string(link::ToString(d.status.state)) : "lost (" + d.lost_reason + ")");
    if (!d.status.participant_code.empty() && d.status.participant_code.view() != "unset")
      label += ", participant " + d.status.participant_code.str();
    const std::string fw = d.status.firmware_profile.str();
    if (!fw.empty()) label += ", " + fw;
    out.push_back({d.device_id, label, fw.find("simulated") != std::string::npos});
  }
  return out;
}

bool LinkDeviceSource::WaitForDevice(const std::string& id,
                                     std::chrono::milliseconds timeout) const {
  return client_->WaitFor(
      id, [](const link::DeviceInfo& d) { return d.alive && d.have_params; }, timeout);
}

bool LinkDeviceSource::Select(const std::string& id) {
  const auto d = client_->Device(id);
  if (!d || !d->alive) return false;
  if (id != selected_) {
    selected_ = id;
    have_seq_ = false;
    last_seq_ = 0;
    profile_of_device_version_.clear();
  }
  return true;
}

std::string LinkDeviceSource::Label() const {
  if (selected_.empty()) return "DDS link (no device selected)";
  const auto d = client_->Device(selected_);
  const bool sim = d && d->status.firmware_profile.view().find("simulated") != std::string::npos;
  return std::string(sim ? "SIMULATED DEVICE " : "DEVICE ") + selected_ + " over the DDS link";
}

bool LinkDeviceSource::simulated() const {
  if (selected_.empty()) return false;
  const auto d = client_->Device(selected_);
  return d && d->status.firmware_profile.view().find("simulated") != std::string::npos;
}

// [SECTION] Commands

void LinkDeviceSource::Send(const DeviceCommand& cmd) {
  Job job{cmd, selected_, device_version_};
  {
    std::lock_guard lock(mu_);
    (cmd.kind == DeviceCommand::Kind::kEstop ? estops_ : commands_).push_back(std::move(job));
  }
  cv_.notify_all();
}

void LinkDeviceSource::Worker(std::deque<Job>* queue) {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !queue->empty(); });
      if (stop_) return;
      job = std::move(queue->front());
      queue->pop_front();
    }
    CommandAck ack = Execute(job);
    std::lock_guard lock(mu_);
    done_.push_back(std::move(ack));
  }
}

CommandAck LinkDeviceSource::Execute(const Job& job) {
  using K = DeviceCommand::Kind;
  const DeviceCommand& c = job.cmd;
  CommandAck ack{c.request_id, c.kind, false, {}};
  if (job.device_id.empty()) {
    ack.reason = "no device selected";
    return ack;
  }
  link::Command cmd;
  cmd.device_id = job.device_id;
  cmd.request_id = client_->NextRequestId();
  switch (c.kind) {
    case K::kStart:
      cmd.kind = link::CommandKind::kStart;
      break;
    case K::kStop:
      cmd.kind = link::CommandKind::kStop;
      break;
    case K::kEstop:
      cmd.kind = link::CommandKind::kEstop;
      break;
    case K::kClearFault:
      cmd.kind = link::CommandKind::kClearFault;
      break;
    case K::kSetLoa:
      cmd.kind = link::CommandKind::kSetLoa;
      cmd.loa_target = c.loa_target;
      cmd.loa_rate_per_s = c.rate_per_s;
      break;
    case K::kSetParams:
      cmd.kind = link::CommandKind::kSetParams;
      cmd.based_on_version = job.based_on_version;
      cmd.schema_hash = controller::kSchemaHash;
      cmd.values = link::ToNamedValues(c.params);
      break;
    case K::kCalibrate:
      cmd.kind = link::CommandKind::kCalibrate;
      break;
    case K::kSetBodyMass:
      cmd.kind = link::CommandKind::kSetParticipant;
      cmd.participant_code = c.participant_code.empty() ? "unset" : c.participant_code;
      cmd.body_mass_kg = c.body_mass_kg;
      break;
  }
  if (c.kind == K::kSetParams) {
    std::lock_guard lock(mu_);
    version_of_request_[cmd.request_id] = c.version;
  }
  const link::Outcome o = client_->SendAndWait(cmd, opts_.ack_timeout);
  char b[200];
  switch (o.status) {
    case link::Outcome::Status::kAcked:
      ack.accepted = o.ack.accepted();
      if (!ack.accepted || o.ack.result == link::AckResult::kAcceptedClamped) {
        std::snprintf(b, sizeof b, "%.*s (reason %u)", static_cast<int>(o.ack.text.size()),
                      o.ack.text.data(), static_cast<unsigned>(o.ack.reason));
        ack.reason = b;
      }
      if (ack.accepted && c.kind == K::kSetParams) {
        std::lock_guard lock(mu_);
        profile_of_device_version_[o.ack.params_version] = c.version;
      }
      break;
    case link::Outcome::Status::kTimeout: {
      std::snprintf(b, sizeof b, "no answer from %s in %.1f s (it may still arrive)",
                    job.device_id.c_str(), static_cast<double>(opts_.ack_timeout.count()) * 1e-3);
      ack.reason = b;
      std::lock_guard lock(mu_);
      waiting_late_[cmd.request_id] = c;
      break;
    }
    case link::Outcome::Status::kDeviceLost:
      ack.reason = "device " + job.device_id + " lost: " + o.detail;
      break;
    case link::Outcome::Status::kNotAllowed:
    case link::Outcome::Status::kSendFailed:
      ack.reason = std::string(link::ToString(o.status)) + ": " + o.detail;
      break;
  }
  return ack;
}

// [SECTION] Poll

double LinkDeviceSource::DeviceTime(std::uint64_t t_us) {
  if (!have_t0_) {
    have_t0_ = true;
    t0_us_ = t_us;
  }
  double t = t_offset_s_ + (static_cast<double>(t_us) - static_cast<double>(t0_us_)) * 1e-6;
  if (t + 1.0 < last_t_s_) {
    // The device restarted (its clock went back): continue from where the traces are.
    t0_us_ = t_us;
    t_offset_s_ = last_t_s_ + 0.004;
    t = t_offset_s_;
  }
  return t;
}

ui::TelemetrySample LinkDeviceSource::ToUiSample(const link::TelemetrySample& s, double t_s) {
  ui::TelemetrySample u;
  u.t_s = t_s;
  using C = ui::Channel;
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& d = s.side[i];
    const bool l = i == 0;
    u[l ? C::kHipLeft : C::kHipRight] = d.hip_rad;
    u[l ? C::kVelLeft : C::kVelRight] = d.hip_vel_rad_s;
    u[l ? C::kTauCmdLeft : C::kTauCmdRight] = d.tau_cmd_Nm;
    u[l ? C::kTauMeasLeft : C::kTauMeasRight] = d.tau_measured_Nm;
    u[l ? C::kPowLeft : C::kPowRight] = d.power_W;
    u[l ? C::kAlphaLeft : C::kAlphaRight] = d.alpha;
    u.heel_strike[i] = d.heel_strike;
  }
  u[C::kBeta] = s.beta;
  u[C::kLoa] = s.loa;
  // exotune-controller --sim: the simulator's moments (the link leaves NaN without).
  u.sim_truth = s.sim_truth;
  if (s.sim_truth) {
    u[C::kNormLeft] = s.normative_moment_Nm[0];
    u[C::kNormRight] = s.normative_moment_Nm[1];
    u[C::kBioLeft] = s.bio_moment_Nm[0];
    u[C::kBioRight] = s.bio_moment_Nm[1];
  }
  return u;
}

ui::DeviceState LinkDeviceSource::ToUiState(const link::DeviceInfo& d) {
  if (!d.alive) return ui::DeviceState::kDisconnected;
  switch (d.status.state) {
    case link::DeviceState::kInit:
    case link::DeviceState::kIdle:
      return ui::DeviceState::kIdle;
    case link::DeviceState::kAssisting:
    case link::DeviceState::kStopping:
      return ui::DeviceState::kAssisting;
    case link::DeviceState::kFaulted:
      return d.status.fault == Fault::kEstop ? ui::DeviceState::kEstop : ui::DeviceState::kFault;
  }
  return ui::DeviceState::kDisconnected;
}

void LinkDeviceSource::Poll(double /*now_s*/, std::vector<ui::TelemetrySample>* telemetry,
                            DeviceStatus* status, std::vector<CommandAck>* acks) {
  {
    std::lock_guard lock(mu_);
    acks->insert(acks->end(), done_.begin(), done_.end());
    done_.clear();
  }
  // Acks that came after their command had been answered as "no answer".
  for (const link::Ack& a : client_->TakeLateAcks()) {
    std::lock_guard lock(mu_);
    auto it = waiting_late_.find(a.request_id);
    if (it == waiting_late_.end()) continue;
    CommandAck late{0, it->second.kind, a.accepted(),
                    "late answer from the device: " +
                        std::string(a.accepted() ? "it was applied after all" : a.text)};
    if (a.accepted() && it->second.kind == DeviceCommand::Kind::kSetParams)
      profile_of_device_version_[a.params_version] = it->second.version;
    acks->push_back(std::move(late));  // request id 0: not the pending apply any more
    waiting_late_.erase(it);
  }
  *status = DeviceStatus{};
  if (selected_.empty()) return;
  const auto d = client_->Device(selected_);
  if (!d) return;

  if (const link::TelemetryRing* ring = client_->Telemetry(selected_)) {
    const auto stats = ring->stats();
    if (have_seq_ && stats.last_seq < last_seq_) last_seq_ = 0;  // the device restarted
    if (!have_seq_) {
      // Joining: the newest second of what is buffered, not a minute of history.
      ring->CopyLatest(250, &raw_);
      have_seq_ = true;
    } else {
      ring->CopySince(last_seq_, &raw_);
    }
    for (const auto& s : raw_) {
      const double t = DeviceTime(s.t_sample_us);
      last_t_s_ = std::max(last_t_s_, t);
      telemetry->push_back(ToUiSample(s, t));
      last_seq_ = s.seq;
    }
  }

  DeviceStatus st;
  st.state = ToUiState(*d);
  st.fault = d->status.fault;
  st.limit = d->status.limit;
  st.running = d->alive && d->status.state == link::DeviceState::kAssisting;
  st.loa = d->status.loa;
  st.loa_target = d->status.loa_target;
  st.loa_rate_per_s = d->status.loa_rate_per_s;
  if (d->have_params) {
    controller::ParamSet p;
    std::string why;
    if (link::ParseParamSet(d->params.values, &p, &why) == link::Reason::kOk) st.applied = p;
    device_version_ = d->params.version;
  }
  st.loa_rate_max_per_s = st.applied[ParamId::kOutLoaRateMax];
  {
    std::lock_guard lock(mu_);
    const auto it = profile_of_device_version_.find(device_version_);
    st.applied_version = it == profile_of_device_version_.end() ? 0 : it->second;
  }
  st.body_mass_kg = d->status.body_mass_kg > 0 ? d->status.body_mass_kg : 70.0;
  st.firmware = d->status.firmware_profile.str();
  if (d->status.t_sample_us > rate_t_us_ + 1'000'000) {
    if (rate_t_us_ != 0 && d->status.ticks > rate_ticks_)
      loop_hz_ = static_cast<double>(d->status.ticks - rate_ticks_) /
                 (static_cast<double>(d->status.t_sample_us - rate_t_us_) * 1e-6);
    rate_ticks_ = d->status.ticks;
    rate_t_us_ = d->status.t_sample_us;
  }
  st.loop_hz = d->alive ? loop_hz_ : 0.0;
  st.overruns = d->status.overruns;
  st.calibration =
      static_cast<ui::DeviceView::Calibration>(std::min<int>(d->status.calibration, 3));
  st.calibration_text = d->status.calibration_text.str();
  if (d->alive && d->status.console_present &&
      d->status.controlling_console.view() != client_->console_id())
    st.controlled_by = d->status.controlling_console.str();
  if (st.calibration == ui::DeviceView::Calibration::kDone) {
    char b[96];
    std::snprintf(b, sizeof b, "; offsets L %.1f°, R %.1f°, torso %.1f°",
                  d->status.imu_offset_rad[0] * 57.29578, d->status.imu_offset_rad[1] * 57.29578,
                  d->status.imu_offset_rad[2] * 57.29578);
    st.calibration_text += b;
  }
  st.t_s = d->status.t_sample_us ? DeviceTime(d->status.t_sample_us) : 0.0;
  if (!d->alive) {
    // The UI shows the loss; the last values stay for reference.
    st.running = false;
  }
  *status = st;
}

}  // namespace exotune::console
