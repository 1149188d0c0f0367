#include "exotune/link/types.hpp"

namespace exotune::link {

std::string_view ToString(DeviceState s) {
  switch (s) {
    case DeviceState::kInit:
      return "init";
    case DeviceState::kIdle:
      return "idle";
    case DeviceState::kAssisting:
      return "assisting";
    case DeviceState::kFaulted:
      return "faulted";
    case DeviceState::kStopping:
      return "stopping";
  }
  return "unknown";
}

std::string_view ToString(CommandKind k) {
  switch (k) {
    case CommandKind::kSetParams:
      return "set_params";
    case CommandKind::kSetParticipant:
      return "set_participant";
    case CommandKind::kSetLoa:
      return "set_loa";
    case CommandKind::kStart:
      return "start";
    case CommandKind::kStop:
      return "stop";
    case CommandKind::kEstop:
      return "estop";
    case CommandKind::kClearFault:
      return "clear_fault";
    case CommandKind::kCalibrate:
      return "calibrate";
  }
  return "unknown";
}

std::string_view ToString(AckResult r) {
  switch (r) {
    case AckResult::kAccepted:
      return "accepted";
    case AckResult::kAcceptedClamped:
      return "accepted_clamped";
    case AckResult::kRejected:
      return "rejected";
  }
  return "unknown";
}

std::string_view ToString(Reason r) {
  switch (r) {
    case Reason::kOk:
      return "ok";
    case Reason::kUnknownKind:
      return "unknown_kind";
    case Reason::kBadConsoleId:
      return "bad_console_id";
    case Reason::kNonFinite:
      return "non_finite";
    case Reason::kOutOfRange:
      return "out_of_range";
    case Reason::kUnknownParam:
      return "unknown_param";
    case Reason::kMissingParam:
      return "missing_param";
    case Reason::kDuplicateParam:
      return "duplicate_param";
    case Reason::kInconsistentParams:
      return "inconsistent_params";
    case Reason::kSchemaMismatch:
      return "schema_mismatch";
    case Reason::kStaleVersion:
      return "stale_version";
    case Reason::kTooManyParams:
      return "too_many_params";
    case Reason::kBadParticipantCode:
      return "bad_participant_code";
    case Reason::kBadBodyMass:
      return "bad_body_mass";
    case Reason::kAbsurdLoaTarget:
      return "absurd_loa_target";
    case Reason::kBadLoaRate:
      return "bad_loa_rate";
    case Reason::kRefusedWhileAssisting:
      return "refused_while_assisting";
    case Reason::kFaultLatched:
      return "fault_latched";
    case Reason::kNotReady:
      return "not_ready";
    case Reason::kControlledElsewhere:
      return "controlled_elsewhere";
    case Reason::kRateLimited:
      return "rate_limited";
    case Reason::kBusy:
      return "busy";
    case Reason::kLoaRateClamped:
      return "loa_rate_clamped";
    case Reason::kLoaTargetClamped:
      return "loa_target_clamped";
    case Reason::kLoopTimeout:
      return "loop_timeout";
    case Reason::kLoopRefused:
      return "loop_refused";
  }
  return "unknown";
}

std::vector<NamedValue> ToNamedValues(const controller::ParamSet& p) {
  std::vector<NamedValue> out;
  out.reserve(controller::kParamCount);
  for (std::size_t i = 0; i < controller::kParamCount; ++i)
    out.push_back({std::string(controller::kParamTable[i].name), p.values[i]});
  return out;
}

}  // namespace exotune::link
