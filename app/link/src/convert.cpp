#include "convert.hpp"

#include <cstring>

#include "dds_util.hpp"

namespace exotune::link::detail {

// Every field of SideTelemetry / SideSample, once (STYLE.md R5).
// clang-format off
#define EXOTUNE_LINK_SIDE_FIELDS(X) \
  X(thigh_rad) X(hip_rad) X(hip_vel_rad_s) X(tau_ext) X(tau_flex) X(eta_ext) X(eta_flex) \
  X(tau_gait) X(tau_sts) X(eta_sts_vel) X(eta_sts_torso) X(tau_sts_mod) X(alpha) \
  X(attenuation) X(tau_gait_mod) X(tau_act) X(tau_scaled_Nm) X(tau_filtered_Nm) \
  X(tau_cmd_Nm) X(tau_measured_Nm) X(motor_vel_rad_s) X(power_W) X(motor_temp_C) \
  X(heel_strike) X(limit)

#define EXOTUNE_LINK_TELEMETRY_FIELDS(X) \
  X(seq) X(t_sample_us) X(torso_rad) X(theta_diff_rad) X(theta_diff_vel_rad_s) X(beta_raw) \
  X(beta) X(quiet_time_s) X(loa) X(loa_target) X(fault_gain) X(fault) X(limit) X(flags)
// clang-format on

void ToMsg(const std::string& device_id, const TelemetrySample& s, exotune_msgs_Telemetry* m) {
  CopyString(m->device_id, device_id);
  m->message_version = kTelemetryVersion;
#define X(f) m->f = s.f;
  EXOTUNE_LINK_TELEMETRY_FIELDS(X)
  for (int i = 0; i < 2; ++i) {
    const SideSample& in = s.side[static_cast<std::size_t>(i)];
    exotune_msgs_SideTelemetry& out = m->side[i];
#undef X
#define X(f) out.f = in.f;
    EXOTUNE_LINK_SIDE_FIELDS(X)
#undef X
  }
  // Without the simulator's truth the moments go as NaN, whatever the sample held.
  m->sim_truth = s.sim_truth;
  for (std::size_t i = 0; i < 2; ++i) {
    m->normative_moment_Nm[i] = s.sim_truth ? s.normative_moment_Nm[i] : TelemetrySample::kNaNf;
    m->bio_moment_Nm[i] = s.sim_truth ? s.bio_moment_Nm[i] : TelemetrySample::kNaNf;
  }
}

void FromMsg(const exotune_msgs_Telemetry& m, TelemetrySample* s) {
#define X(f) s->f = m.f;
  EXOTUNE_LINK_TELEMETRY_FIELDS(X)
  for (int i = 0; i < 2; ++i) {
    const exotune_msgs_SideTelemetry& in = m.side[i];
    SideSample& out = s->side[static_cast<std::size_t>(i)];
#undef X
#define X(f) out.f = in.f;
    EXOTUNE_LINK_SIDE_FIELDS(X)
#undef X
  }
  s->sim_truth = m.sim_truth;
  for (std::size_t i = 0; i < 2; ++i) {
    s->normative_moment_Nm[i] = m.sim_truth ? m.normative_moment_Nm[i] : TelemetrySample::kNaNf;
    s->bio_moment_Nm[i] = m.sim_truth ? m.bio_moment_Nm[i] : TelemetrySample::kNaNf;
  }
}

void ToMsg(const std::string& device_id, const DeviceStatus& s, exotune_msgs_Status* m) {
  CopyString(m->device_id, device_id);
  m->message_version = kMessageVersion;
  m->seq = s.seq;
  m->t_sample_us = s.t_sample_us;
  m->state = static_cast<std::uint8_t>(s.state);
  m->fault = static_cast<std::uint16_t>(s.fault);
  m->limit = static_cast<std::uint16_t>(s.limit);
  m->loa = s.loa;
  m->loa_target = s.loa_target;
  m->loa_rate_per_s = s.loa_rate_per_s;
  m->ramp_frozen = s.ramp_frozen;
  m->console_present = s.console_present;
  CopyString(m->controlling_console, s.controlling_console.view());
  m->params_version = s.params_version;
  m->schema_hash = s.schema_hash;
  CopyString(m->participant_code, s.participant_code.view());
  m->body_mass_kg = s.body_mass_kg;
  CopyString(m->firmware_profile, s.firmware_profile.view());
  m->ticks = s.ticks;
  m->overruns = s.overruns;
  m->jitter_max_us = s.jitter_max_us;
  m->tick_max_us = s.tick_max_us;
  m->telemetry_dropped = s.telemetry_dropped;
  m->commands_accepted = s.commands_accepted;
  m->commands_rejected = s.commands_rejected;
  m->last_request_id = s.last_request_id;
  m->calibration = s.calibration;
  CopyString(m->calibration_text, s.calibration_text.view());
  m->imu_offset_left_rad = s.imu_offset_rad[0];
  m->imu_offset_right_rad = s.imu_offset_rad[1];
  m->imu_offset_torso_rad = s.imu_offset_rad[2];
}

void FromMsg(const exotune_msgs_Status& m, DeviceStatus* s) {
  s->seq = m.seq;
  s->t_sample_us = m.t_sample_us;
  s->state = static_cast<DeviceState>(m.state);
  s->fault = static_cast<controller::Fault>(m.fault);
  s->limit = static_cast<controller::Fault>(m.limit);
  s->loa = m.loa;
  s->loa_target = m.loa_target;
  s->loa_rate_per_s = m.loa_rate_per_s;
  s->ramp_frozen = m.ramp_frozen;
  s->console_present = m.console_present;
  s->controlling_console.Set(m.controlling_console);
  s->params_version = m.params_version;
  s->schema_hash = m.schema_hash;
  s->participant_code.Set(m.participant_code);
  s->body_mass_kg = m.body_mass_kg;
  s->firmware_profile.Set(m.firmware_profile);
  s->ticks = m.ticks;
  s->overruns = m.overruns;
  s->jitter_max_us = m.jitter_max_us;
  s->tick_max_us = m.tick_max_us;
  s->telemetry_dropped = m.telemetry_dropped;
  s->commands_accepted = m.commands_accepted;
  s->commands_rejected = m.commands_rejected;
  s->last_request_id = m.last_request_id;
  s->calibration = m.calibration;
  s->calibration_text.Set(m.calibration_text);
  s->imu_offset_rad = {m.imu_offset_left_rad, m.imu_offset_right_rad, m.imu_offset_torso_rad};
}

namespace {

void FillSeq(const std::vector<NamedValue>& values, dds_sequence_exotune_msgs_NamedValue* seq,
             std::vector<exotune_msgs_NamedValue>* storage) {
  const std::size_t n = values.size() < kMaxParamsOnWire ? values.size() : kMaxParamsOnWire;
  storage->assign(n, exotune_msgs_NamedValue{});
  for (std::size_t i = 0; i < n; ++i) {
    CopyString((*storage)[i].name, values[i].name);
    (*storage)[i].value = values[i].value;
  }
  seq->_maximum = static_cast<std::uint32_t>(n);
  seq->_length = static_cast<std::uint32_t>(n);
  seq->_buffer = storage->data();
  seq->_release = false;
}

std::vector<NamedValue> ReadSeq(const dds_sequence_exotune_msgs_NamedValue& seq) {
  std::vector<NamedValue> out;
  out.reserve(seq._length);
  for (std::uint32_t i = 0; i < seq._length; ++i)
    out.push_back({std::string(seq._buffer[i].name), seq._buffer[i].value});
  return out;
}

}  // namespace

void ToMsg(const std::string& device_id, const AppliedParams& p, exotune_msgs_AppliedParams* m,
           std::vector<exotune_msgs_NamedValue>* storage) {
  CopyString(m->device_id, device_id);
  m->message_version = kMessageVersion;
  m->version = p.version;
  m->schema_hash = p.schema_hash;
  m->request_id = p.request_id;
  m->t_applied_us = p.t_applied_us;
  FillSeq(p.values, &m->values, storage);
}

void FromMsg(const exotune_msgs_AppliedParams& m, AppliedParams* p) {
  p->version = m.version;
  p->schema_hash = m.schema_hash;
  p->request_id = m.request_id;
  p->t_applied_us = m.t_applied_us;
  p->values = ReadSeq(m.values);
}

void ToMsg(const Command& c, exotune_msgs_Command* m,
           std::vector<exotune_msgs_NamedValue>* storage) {
  CopyString(m->device_id, c.device_id);
  m->message_version = kMessageVersion;
  m->request_id = c.request_id;
  CopyString(m->console_id, c.console_id);
  m->kind = static_cast<std::uint8_t>(c.kind);
  m->t_sent_us = c.t_sent_us;
  m->based_on_version = c.based_on_version;
  m->schema_hash = c.schema_hash;
  FillSeq(c.values, &m->values, storage);
  CopyString(m->participant_code, c.participant_code);
  m->body_mass_kg = c.body_mass_kg;
  m->loa_target = c.loa_target;
  m->loa_rate_per_s = c.loa_rate_per_s;
}

void FromMsg(const exotune_msgs_Command& m, Command* c) {
  c->device_id = m.device_id;
  c->request_id = m.request_id;
  c->console_id = m.console_id;
  c->kind = static_cast<CommandKind>(m.kind);
  c->t_sent_us = m.t_sent_us;
  c->based_on_version = m.based_on_version;
  c->schema_hash = m.schema_hash;
  c->values = ReadSeq(m.values);
  c->participant_code = m.participant_code;
  c->body_mass_kg = m.body_mass_kg;
  c->loa_target = m.loa_target;
  c->loa_rate_per_s = m.loa_rate_per_s;
}

void ToMsg(const Ack& a, exotune_msgs_Ack* m) {
  CopyString(m->device_id, a.device_id);
  m->message_version = kMessageVersion;
  m->request_id = a.request_id;
  CopyString(m->console_id, a.console_id);
  m->kind = static_cast<std::uint8_t>(a.kind);
  m->result = static_cast<std::uint8_t>(a.result);
  m->reason = static_cast<std::uint16_t>(a.reason);
  CopyString(m->text, a.text);
  m->duplicate = a.duplicate;
  m->params_version = a.params_version;
  m->loa_target = a.loa_target;
  m->loa_rate_per_s = a.loa_rate_per_s;
  m->t_sent_us = a.t_sent_us;
  m->t_device_us = a.t_device_us;
}

void FromMsg(const exotune_msgs_Ack& m, Ack* a) {
  a->device_id = m.device_id;
  a->request_id = m.request_id;
  a->console_id = m.console_id;
  a->kind = static_cast<CommandKind>(m.kind);
  a->result = static_cast<AckResult>(m.result);
  a->reason = static_cast<Reason>(m.reason);
  a->text = m.text;
  a->duplicate = m.duplicate;
  a->params_version = m.params_version;
  a->loa_target = m.loa_target;
  a->loa_rate_per_s = m.loa_rate_per_s;
  a->t_sent_us = m.t_sent_us;
  a->t_device_us = m.t_device_us;
}

}  // namespace exotune::link::detail
