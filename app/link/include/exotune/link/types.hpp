// The link's messages as plain C++ values (no DDS type appears outside app/link/src).
//
// They mirror app/link/msgs/exotune_link.idl field for field; the conversion lives in
// src/convert.cpp and is checked by tests/link/convert_test.cpp. Numbers of every enum
// are stable (acks and SQLite event rows carry them) and never reused.
#pragma once

#include <array>
#include <cstdint>
#include <exotune/controller/fault.hpp>
#include <exotune/controller/params.hpp>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace exotune::link {

inline constexpr std::uint16_t kMessageVersion = 1;
inline constexpr std::uint16_t kTelemetryVersion = 2;   // Telemetry: 2 added the sim truth
inline constexpr std::size_t kDeviceIdMax = 32;         // string<32>
inline constexpr std::size_t kConsoleIdMax = 63;        // string<63>
inline constexpr std::size_t kParticipantCodeMax = 32;  // string<32>
inline constexpr std::size_t kAckTextMax = 159;         // string<159>
inline constexpr std::size_t kMaxParamsOnWire = 128;    // sequence<NamedValue, 128>

// A bounded, trivially copyable string (so it can cross lock-free queues).
template <std::size_t N>
struct FixedString {
  std::array<char, N + 1> data{};
  constexpr FixedString() = default;
  FixedString(std::string_view s) { Set(s); }  // NOLINT: implicit on purpose
  void Set(std::string_view s) {
    const std::size_t n = s.size() < N ? s.size() : N;
    for (std::size_t i = 0; i < n; ++i) data[i] = s[i];
    data[n] = '\0';
  }
  std::string_view view() const { return std::string_view(data.data()); }
  std::string str() const { return std::string(view()); }
  bool empty() const { return data[0] == '\0'; }
  friend bool operator==(const FixedString& a, const FixedString& b) {
    return a.view() == b.view();
  }
};

// The device's state as the link reports it (Status.state).
enum class DeviceState : std::uint8_t {
  kInit = 0,       // starting up, devices not ready
  kIdle = 1,       // motors inactive, ready to start
  kAssisting = 2,  // the law drives the motors
  kFaulted = 3,    // latched fault: torque ramped to zero; clear_fault needed
  kStopping = 4,   // ramping down after stop
};
std::string_view ToString(DeviceState s);

enum class CommandKind : std::uint8_t {
  kSetParams = 1,       // a whole parameter set, based on the version the console saw
  kSetParticipant = 2,  // participant code and body mass; refused while assisting
  kSetLoa = 3,          // level-of-assistance target and ramp rate
  kStart = 4,
  kStop = 5,
  kEstop = 6,  // accepted in every state, never queued behind other commands
  kClearFault = 7,
  kCalibrate = 8,  // quiet-standing IMU calibration; refused while assisting
};
std::string_view ToString(CommandKind k);

enum class AckResult : std::uint8_t {
  kAccepted = 0,
  kAcceptedClamped = 1,  // accepted with a value clamped to a device limit (text says which)
  kRejected = 2,
};
std::string_view ToString(AckResult r);

// Why a command was answered as it was. Bands: 1-29 the command itself, 30-49 the
// device's state, 50-69 flow control, 70-79 clamps, 80+ the loop.
enum class Reason : std::uint16_t {
  kOk = 0,
  kUnknownKind = 1,
  kBadConsoleId = 2,
  kNonFinite = 3,
  kOutOfRange = 4,
  kUnknownParam = 5,
  kMissingParam = 6,
  kDuplicateParam = 7,
  kInconsistentParams = 8,
  kSchemaMismatch = 9,
  kStaleVersion = 10,
  kTooManyParams = 11,
  kBadParticipantCode = 12,
  kBadBodyMass = 13,
  kAbsurdLoaTarget = 14,
  kBadLoaRate = 15,
  kRefusedWhileAssisting = 30,
  kFaultLatched = 31,
  kNotReady = 32,
  kControlledElsewhere = 33,  // another console controls the device (stop, e-stop still taken)
  kRateLimited = 50,
  kBusy = 51,
  kLoaRateClamped = 70,
  kLoaTargetClamped = 71,
  kLoopTimeout = 80,  // the loop did not take the command in time: it was NOT applied
  kLoopRefused = 81,  // the loop refused it at the tick boundary (text says why)
};
std::string_view ToString(Reason r);

struct NamedValue {
  std::string name;  // the parameter table's dotted name
  double value = 0.0;
};

// console -> device. Fields outside the kind's set are ignored (IDL: Command).
struct Command {
  std::string device_id;
  std::uint64_t request_id = 0;  // unique per console; a retry reuses it
  std::string console_id;
  CommandKind kind = CommandKind::kStop;
  std::uint64_t t_sent_us = 0;
  // kSetParams
  std::uint64_t based_on_version = 0;
  std::uint64_t schema_hash = 0;
  std::vector<NamedValue> values;
  // kSetParticipant
  std::string participant_code;
  double body_mass_kg = 0.0;
  // kSetLoa
  double loa_target = 0.0;
  double loa_rate_per_s = 0.0;
};

// The whole set as names and values, in table order (for kSetParams and AppliedParams).
std::vector<NamedValue> ToNamedValues(const controller::ParamSet& p);

// device -> console.
struct Ack {
  std::string device_id;
  std::uint64_t request_id = 0;
  std::string console_id;
  CommandKind kind = CommandKind::kStop;
  AckResult result = AckResult::kRejected;
  Reason reason = Reason::kOk;
  std::string text;
  bool duplicate = false;  // the answer to a retry: the command was not applied again
  std::uint64_t params_version = 0;
  double loa_target = 0.0;
  double loa_rate_per_s = 0.0;
  std::uint64_t t_sent_us = 0;
  std::uint64_t t_device_us = 0;
  bool accepted() const { return result != AckResult::kRejected; }
};

// One hip, one tick (IDL: SideTelemetry). NaN means "not available this tick".
struct SideSample {
  float thigh_rad = 0, hip_rad = 0, hip_vel_rad_s = 0;
  float tau_ext = 0, tau_flex = 0, eta_ext = 0, eta_flex = 0, tau_gait = 0;
  float tau_sts = 0, eta_sts_vel = 0, eta_sts_torso = 0, tau_sts_mod = 0;
  float alpha = 0, attenuation = 1, tau_gait_mod = 0, tau_act = 0;
  float tau_scaled_Nm = 0, tau_filtered_Nm = 0, tau_cmd_Nm = 0;
  float tau_measured_Nm = 0, motor_vel_rad_s = 0, power_W = 0, motor_temp_C = 0;
  bool heel_strike = false;
  std::uint16_t limit = 0;
};

// Telemetry flag bits (IDL kFlag*).
inline constexpr std::uint32_t kFlagAssisting = 1;
inline constexpr std::uint32_t kFlagEstop = 2;
inline constexpr std::uint32_t kFlagConsoleLost = 4;
inline constexpr std::uint32_t kFlagRampFrozen = 8;

// One control tick (IDL: Telemetry without the device id, which the server adds).
// Trivially copyable: it crosses the lock-free queue from the real-time loop.
struct TelemetrySample {
  std::uint64_t seq = 0;          // tick counter; the console counts gaps as loss
  std::uint64_t t_sample_us = 0;  // device CLOCK_MONOTONIC [us]
  float torso_rad = 0, theta_diff_rad = 0, theta_diff_vel_rad_s = 0;
  float beta_raw = 0, beta = 0, quiet_time_s = 0;
  float loa = 0, loa_target = 0, fault_gain = 1;
  std::uint16_t fault = 0, limit = 0;
  std::uint32_t flags = 0;
  std::array<SideSample, 2> side{};
  // Telemetry version 2: the simulator's truth per side [N·m], flexion positive
  // (exotune-controller --sim only). Hardware: sim_truth false, the moments NaN.
  static constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
  bool sim_truth = false;
  std::array<float, 2> normative_moment_Nm = {kNaNf, kNaNf};  // activity's moment/kg x mass
  std::array<float, 2> bio_moment_Nm = {kNaNf, kNaNf};        // normative - exo delivered
};

// The device's state (IDL: Status). The loop fills what it knows; the server adds the
// device id, seq, console presence and the command counters.
struct DeviceStatus {
  std::uint64_t t_sample_us = 0;
  DeviceState state = DeviceState::kInit;
  controller::Fault fault = controller::Fault::kNone;
  controller::Fault limit = controller::Fault::kNone;
  double loa = 0.0, loa_target = 0.0, loa_rate_per_s = 0.0;
  bool ramp_frozen = false;
  std::uint64_t params_version = 0;
  std::uint64_t schema_hash = controller::kSchemaHash;
  FixedString<kParticipantCodeMax> participant_code;
  double body_mass_kg = 0.0;
  FixedString<32> firmware_profile;
  std::uint64_t ticks = 0, overruns = 0;
  float jitter_max_us = 0, tick_max_us = 0;
  // Filled by the server (values from the loop are ignored):
  std::uint64_t seq = 0;
  bool console_present = false;
  FixedString<kConsoleIdMax> controlling_console;
  std::uint64_t telemetry_dropped = 0, commands_accepted = 0, commands_rejected = 0;
  std::uint64_t last_request_id = 0;
  // The quiet-standing IMU calibration (IDL kCalib*) and the offsets in use.
  std::uint8_t calibration = 0;  // 0 none, 1 running, 2 done, 3 refused
  FixedString<63> calibration_text;
  std::array<float, 3> imu_offset_rad{};  // left thigh, right thigh, torso
};

// The applied parameter set (IDL: AppliedParams), as the console sees it.
struct AppliedParams {
  std::uint64_t version = 0;
  std::uint64_t schema_hash = 0;
  std::uint64_t request_id = 0;
  std::uint64_t t_applied_us = 0;
  std::vector<NamedValue> values;
};

}  // namespace exotune::link
