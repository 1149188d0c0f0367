#include "exotune/device/ak80_actuator.hpp"

#include <cmath>

namespace exotune::device {

std::string_view ToString(LifecycleState s) {
  switch (s) {
    case LifecycleState::kUnconfigured:
      return "unconfigured";
    case LifecycleState::kInactive:
      return "inactive";
    case LifecycleState::kActivating:
      return "activating";
    case LifecycleState::kActive:
      return "active";
    case LifecycleState::kDeactivating:
      return "deactivating";
    case LifecycleState::kError:
      return "error";
  }
  return "unknown";
}

std::string_view ToString(MotorError e) {
  switch (e) {
    case MotorError::kNone:
      return "none";
    case MotorError::kNoReply:
      return "no reply";
    case MotorError::kErrorByte:
      return "error byte set";
    case MotorError::kSendFailed:
      return "frame could not be sent";
  }
  return "unknown";
}

Ak80Bus::Ak80Bus(CanBus* bus, const ak80::FirmwareProfile& profile, std::array<int, 2> motor_ids,
                 Ak80BusOptions options)
    : bus_(bus), profile_(profile), options_(options) {
  for (int id : motor_ids) motors_[count_++].id = id;
}

bool Ak80Bus::all_active() const {
  for (std::size_t i = 0; i < count_; ++i) {
    if (motors_[i].state != LifecycleState::kActive) return false;
  }
  return true;
}

bool Ak80Bus::all_inactive() const {
  for (std::size_t i = 0; i < count_; ++i) {
    const auto s = motors_[i].state;
    if (s != LifecycleState::kInactive && s != LifecycleState::kUnconfigured &&
        s != LifecycleState::kError)
      return false;
  }
  return true;
}

void Ak80Bus::Configure() {
  CanFrame f;
  for (int n = 0; n < 1024 && bus_->Receive(&f, Deadline::Now()).ok(); ++n) {
  }
  counters_ = {};
  poll_status_ = send_status_ = Status::Ok();
  can_state_ = CanControllerState::kActive;
  for (std::size_t i = 0; i < count_; ++i) {
    Motor& m = motors_[i];
    const int id = m.id;
    m = Motor{};
    m.id = id;
    m.state = LifecycleState::kInactive;
  }
}

void Ak80Bus::Cleanup() {
  for (std::size_t i = 0; i < count_; ++i) {
    motors_[i].state = LifecycleState::kUnconfigured;
    motors_[i].step = Step::kNone;
  }
}

Status Ak80Bus::SendFrame(Motor& m, const CanFrame& f, std::uint64_t now_us) {
  const Status s = bus_->Send(f, Deadline::Now());
  send_status_ = s;
  if (!s.ok()) {
    ++counters_.send_failures;
    return s;
  }
  m.last_sent = f;
  if (m.unanswered == 0) m.first_unanswered_us = now_us;
  ++m.unanswered;
  return s;
}

void Ak80Bus::SendStep(Motor& m, std::uint64_t now_us) {
  const auto zero = ak80::EncodeCommand(profile_, m.id, ak80::MitCommand{});
  Status s = Status::Ok();
  switch (m.step) {
    case Step::kZeroBefore:
    case Step::kEnter:
      // Zero torque first (the firmware may remember a command), then enter motor mode.
      s = SendFrame(m, zero.frame, now_us);
      if (s.ok()) s = SendFrame(m, *ak80::EncodeSpecial(m.id, ak80::Special::kEnter), now_us);
      m.step = Step::kEnter;
      break;
    case Step::kZeroAfter:
      s = SendFrame(m, zero.frame, now_us);
      break;
    case Step::kZeroExit:
    case Step::kExit:
      s = SendFrame(m, zero.frame, now_us);
      if (s.ok()) s = SendFrame(m, *ak80::EncodeSpecial(m.id, ak80::Special::kExit), now_us);
      m.step = Step::kExit;
      break;
    case Step::kNone:
      return;
  }
  // An exit that could not go out (interface down, bus-off) is not an attempt: the motor
  // still holds its last command, so the step is retried every step timeout until the
  // zero torque and the exit are on the bus (the runtime bounds how long shutdown waits).
  if (s.ok() || m.state != LifecycleState::kDeactivating) ++m.attempts;
  m.step_sent_us = now_us;
  m.replies_at_step = m.reading.replies;
  if (!s.ok() && m.state == LifecycleState::kActivating) {
    m.state = LifecycleState::kError;
    m.error = MotorError::kSendFailed;
    m.step = Step::kNone;
  }
}

void Ak80Bus::BeginActivate(std::uint64_t now_us) {
  for (std::size_t i = 0; i < count_; ++i) {
    Motor& m = motors_[i];
    if (m.state != LifecycleState::kInactive && m.state != LifecycleState::kError) continue;
    m.state = LifecycleState::kActivating;
    m.error = MotorError::kNone;
    m.step = Step::kZeroBefore;
    m.attempts = 0;
    SendStep(m, now_us);
  }
}

void Ak80Bus::BeginDeactivate(std::uint64_t now_us) {
  for (std::size_t i = 0; i < count_; ++i) {
    Motor& m = motors_[i];
    if (m.state == LifecycleState::kUnconfigured || m.state == LifecycleState::kInactive ||
        m.state == LifecycleState::kDeactivating)
      continue;
    // kError too: the motor may be in motor mode after a failed activation.
    m.state = LifecycleState::kDeactivating;
    m.step = Step::kZeroExit;
    m.attempts = 0;
    SendStep(m, now_us);
  }
}

void Ak80Bus::AdvanceStep(Motor& m, std::uint64_t now_us) {
  if (m.step == Step::kNone) return;
  const bool answered = m.reading.replies > m.replies_at_step;
  if (answered) {
    const bool error_byte = m.reading.reply.error_code.value_or(0) != 0;
    switch (m.step) {
      case Step::kEnter:
        m.step = Step::kZeroAfter;
        m.attempts = 0;
        SendStep(m, now_us);
        return;
      case Step::kZeroAfter:
        m.step = Step::kNone;
        if (error_byte) {
          m.state = LifecycleState::kError;
          m.error = MotorError::kErrorByte;
        } else {
          m.state = LifecycleState::kActive;
        }
        return;
      case Step::kExit:
        m.step = Step::kNone;
        m.state = LifecycleState::kInactive;
        return;
      default:
        return;
    }
  }
  if (now_us - m.step_sent_us < options_.step_timeout_us) return;
  if (m.attempts < options_.step_attempts) {
    SendStep(m, now_us);
    return;
  }
  // Gave up.
  if (m.state == LifecycleState::kDeactivating) {
    ++counters_.unconfirmed_exits;
    m.state = LifecycleState::kInactive;
  } else {
    m.state = LifecycleState::kError;
    m.error = MotorError::kNoReply;
    // Leave it safe: it may have entered motor mode without us hearing the reply.
    const auto zero = ak80::EncodeCommand(profile_, m.id, ak80::MitCommand{});
    SendFrame(m, zero.frame, now_us);
    SendFrame(m, *ak80::EncodeSpecial(m.id, ak80::Special::kExit), now_us);
  }
  m.step = Step::kNone;
}

void Ak80Bus::OnFrame(const CanFrame& f, std::uint64_t now_us) {
  ++counters_.frames;
  if (f.error) {
    ++counters_.error_frames;
    if (const auto st = ErrorFrameState(f)) {
      if (*st == CanControllerState::kPassive && can_state_ != CanControllerState::kPassive)
        ++counters_.passive_events;
      if (*st == CanControllerState::kBusOff && can_state_ != CanControllerState::kBusOff)
        ++counters_.bus_off_events;
      can_state_ = *st;
    }
    return;
  }
  // A frame with a motor ID of ours as its standard ID and 8 bytes that decodes as a
  // command is another host's traffic (or our own looped back): not a reply.
  ak80::MitReply r;
  const ak80::DecodeError e = ak80::DecodeReply(profile_, f, &r);
  if (e != ak80::DecodeError::kNone) {
    ++counters_.corrupt;
    return;
  }
  for (std::size_t i = 0; i < count_; ++i) {
    Motor& m = motors_[i];
    if (r.motor_id != m.id) continue;
    m.reading.have = true;
    m.reading.t_us = now_us;
    m.reading.reply = r;
    ++m.reading.replies;
    m.unanswered = 0;
    return;
  }
  ++counters_.unknown_motor;
}

Status Ak80Bus::Poll(std::uint64_t now_us) {
  CanFrame f;
  Status result = Status::Ok();
  for (int n = 0; n < 256; ++n) {  // bounded: a flooded bus cannot hold the loop
    const Status s = bus_->Receive(&f, Deadline::Now());
    if (s.code == StatusCode::kTimeout) break;
    if (!s.ok()) {
      result = s;
      if (!f.error) break;  // interface down or I/O error: nothing more to read now
    }
    OnFrame(f, now_us);
  }
  poll_status_ = result;
  for (std::size_t i = 0; i < count_; ++i) AdvanceStep(motors_[i], now_us);
  return result;
}

Status Ak80Bus::SendTorque(std::size_t i, double torque_Nm, std::uint64_t now_us) {
  if (i >= count_ || motors_[i].state != LifecycleState::kActive) return {StatusCode::kInvalid, 0};
  Motor& m = motors_[i];
  ak80::MitCommand c;
  c.torque_Nm = torque_Nm;
  const auto enc = ak80::EncodeCommand(profile_, m.id, c);
  if (!enc.ok()) return {StatusCode::kInvalid, 0};
  if (enc.clamped) ++counters_.clamped_commands;
  return SendFrame(m, enc.frame, now_us);
}

std::uint64_t Ak80Bus::reply_age_us(std::size_t i, std::uint64_t now_us) const {
  const Motor& m = motors_[i];
  if (m.unanswered == 0) return m.reading.have ? now_us - m.reading.t_us : 0;
  const std::uint64_t since = m.reading.have && m.reading.t_us < m.first_unanswered_us
                                  ? m.reading.t_us
                                  : m.first_unanswered_us;
  return now_us > since ? now_us - since : 0;
}

}  // namespace exotune::device
