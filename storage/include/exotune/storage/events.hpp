// The session event vocabulary: what the console and the device link log while a
// participant wears the device. Each kind is a plain struct; an Event is one of them
// with its wall-clock time. Stored as (t_us, kind, JSON data) in the events table, so a
// new field is backwards compatible (absent fields read as their defaults).
//
// Kind names are stable strings (they are in the database and in exported CSV):
//   loa_change, param_apply, param_ack, feedback, fault, fault_cleared, estop,
//   connection_lost, connection_restored, note
#pragma once

#include <cstdint>
#include <exotune/controller/fault.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace exotune::storage {

// The clinician asked for a level of assistance (LoA) and ramp rate; what the
// controller accepted (it clamps to [0, 1] and to output.loa_rate_max).
struct LoaChange {
  double requested_target = 0.0;  // [0, 1] as asked
  double requested_rate_per_s = 0.0;
  double target = 0.0;      // as accepted
  double rate_per_s = 0.0;  // as accepted
  bool clamped = false;     // target or rate was clamped
  bool refused = false;     // e.g. while a fault is latched: nothing changed
};

// One parameter changed by an apply, in SI units.
struct ParamDelta {
  std::string name;
  double old_value = 0.0;
  double new_value = 0.0;
};

// A parameter set was sent to the device. Its acknowledgement is a ParamAck with the
// same request_id (the ack comes back asynchronously over the link).
struct ParamApply {
  std::uint32_t request_id = 0;
  std::optional<int> profile_version;  // the saved version applied, if any
  std::vector<ParamDelta> changes;
};

enum class AckResult : std::uint8_t { kAccepted, kRejected, kTimeout };
std::string_view ToString(AckResult r);

struct ParamAck {
  std::uint32_t request_id = 0;
  AckResult result = AckResult::kAccepted;
  int reason_code = 0;  // controller::ParamError (or a link code); 0 = ok
  std::string reason;   // in words, e.g. "gait.k_ext.left above maximum"
  double latency_s = 0.0;
};

// What the participant said, in their words (saved with the change it led to).
struct FeedbackNote {
  std::string text;
  std::optional<int> profile_version;
};

// A fault raised by the device or the loop (controller::Fault, stable numbers).
struct FaultEvent {
  std::uint16_t code = 0;
  std::string text;  // controller::ToString at the time of logging
  bool latched = true;
};
struct FaultCleared {
  std::uint16_t code = 0;
  std::string by;  // who cleared it
};

enum class EstopSource : std::uint8_t { kConsole, kDevice, kButton };
std::string_view ToString(EstopSource s);
struct Estop {
  EstopSource source = EstopSource::kConsole;
};

// The link between console and device: lost after the liveliness lease, restored.
struct ConnectionLost {
  std::string peer;  // device id or console id
};
struct ConnectionRestored {
  std::string peer;
  double outage_s = 0.0;
};

// Free text by the operator (not participant feedback).
struct OperatorNote {
  std::string text;
};

using EventData =
    std::variant<LoaChange, ParamApply, ParamAck, FeedbackNote, FaultEvent, FaultCleared, Estop,
                 ConnectionLost, ConnectionRestored, OperatorNote>;

struct Event {
  std::int64_t t_us = 0;  // wall clock, microseconds since the Unix epoch
  EventData data;
};

// A stored event: the row id and the session it belongs to.
struct StoredEvent {
  std::int64_t id = 0;
  std::int64_t session_id = 0;
  Event event;
};

std::string_view KindName(const EventData& e);
// One line in words, for logs and CSV: "LoA target 0.40 at 0.05/s (clamped)".
std::string Describe(const EventData& e);
// Convenience constructors that fill the text from the controller's tables.
FaultEvent MakeFaultEvent(controller::Fault f);

// JSON (text) form of the data, without the kind; and back. Throws StorageError
// (kInvalid) on an unknown kind or malformed data.
std::string EventDataToJson(const EventData& e);
EventData EventDataFromJson(std::string_view kind, std::string_view json);

}  // namespace exotune::storage
