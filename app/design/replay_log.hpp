// The replay log format (issue 8, app/design/REPLAY.md): the law's inputs, one CSV row
// per tick, and a small writer the daemon can include to record them.
//
// A log is a header line of column names, then one row per tick at a constant rate.
// `time_s` comes first; the other columns may come in any order and unknown columns
// are ignored by the reader. Lines starting with '#' before the header are comments
// (the writer puts the format and the loop rate there: "# rate_hz=250"). Numbers are written in the
// shortest form that reads back to the same double (std::to_chars), so a replay sees exactly the
// values the law saw on the device.
//
// The writer is header-only and depends on the law's types only, so the daemon
// (exotune-controller --record-inputs) can include it without linking the design tool.
//
// Beside the log, the parameter sets the law was given (the sidecar LOG.params.jsonl,
// ParamsSidecarPath): one JSON object a line, written with FormatParamRecord, which the
// log's param_version column refers to.
//
// @note FormatRecordRow is real-time safe: no allocation, no exceptions, no I/O. The
//       caller formats into its own buffer on the loop thread and hands the bytes to a
//       writer thread (or formats on the writer thread from a copy of the inputs).
#pragma once

#include <array>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <exotune/controller/controller.hpp>
#include <string_view>

namespace exotune::replay {

// Column names: the contract between the daemon, the replay and lab scripts.
namespace col {
// Required.
inline constexpr std::string_view kTime = "time_s";  // tick time [s], first column
inline constexpr std::array<std::string_view, 2> kThigh = {"thigh_l_rad", "thigh_r_rad"};
inline constexpr std::string_view kTorso = "torso_rad";  // forward lean positive
// The heel-strike detector's IMU channels: required unless both heel_strike_* are given.
inline constexpr std::array<std::string_view, 2> kAccelNormal = {"accel_normal_l_mps2",
                                                                 "accel_normal_r_mps2"};
inline constexpr std::string_view kAccelVerticalTorso = "accel_vertical_torso_mps2";
// Optional: measured hip velocity (else the law differentiates and filters).
inline constexpr std::array<std::string_view, 2> kHipVel = {"hip_vel_l_rad_s", "hip_vel_r_rad_s"};
// Optional: external heel strikes, 0/1 (force plates, foot switches) replace the detector.
inline constexpr std::array<std::string_view, 2> kHeelStrike = {"heel_strike_l", "heel_strike_r"};
// Optional, written by the daemon so a replay is bit-for-bit: the dt the loop passed
// to Tick, whether each IMU delivered a new sample this tick (0: the last one is held),
// and the emergency stop.
inline constexpr std::string_view kDt = "dt_s";
inline constexpr std::array<std::string_view, 2> kThighValid = {"thigh_l_valid", "thigh_r_valid"};
inline constexpr std::string_view kTorsoValid = "torso_valid";
inline constexpr std::string_view kEstop = "estop";
// Optional, written by the daemon: the torque it commanded (compared, never used as input).
inline constexpr std::array<std::string_view, 2> kTauCmd = {"tau_cmd_l_Nm", "tau_cmd_r_Nm"};
// Optional, written by the daemon: the law's limit code on the tick (ControllerOutput::
// limit, controller/fault.hpp: 0 none, 96-99), compared like tau_cmd, never used as input.
// The firmware profile's clip (100) is the runtime's, outside the law: not in it.
inline constexpr std::string_view kLimit = "limit";
// Optional, together, written by the daemon: the level-of-assistance request in effect at
// the tick boundary (target, unitless in [0, 1]; ramp rate [1/s], > 0, as asked: the law
// clamps it to output.loa_rate_max, and reports kLimitLoaRate while it ramps). The replay calls
// RequestLoa(target, rate) before a row whose pair differs from the row before (and before
// row 0), so a level changed during a session replays bit for bit.
inline constexpr std::string_view kLoaTarget = "loa_target";
inline constexpr std::string_view kLoaRate = "loa_rate_per_s";
// Optional, written by the daemon: what else the law was given at this tick boundary, so a
// session with parameter changes, stops, faults and clears replays bit for bit. The replay
// applies them before the tick in this order: law_reset, fault_raised, ramp_frozen,
// fault_clear, mass_kg, param_version, then the level request above.
//  - param_version: the version of the parameter set the law runs or fades to (an integer
//    >= 1); the sets are in the sidecar, each with how it was applied (at once, or a
//    cross-fade, app/design/param_crossfade.hpp). Where it changes the set is applied.
//  - mass_kg: the body mass the law scales by; set where it changes.
//  - law_reset: 1 when the law was Reset() since the last tick (the end of a Stop's ramp).
//  - fault_clear: 1 when ClearFault() was called before this tick.
//  - fault_raised: the fault number raised into the law from outside it (a device or loop
//    fault, controller/fault.hpp) that latched before this tick; 0 none.
//  - ramp_frozen: 1 while the level-of-assistance ramp is frozen (console lost).
inline constexpr std::string_view kParamVersion = "param_version";
inline constexpr std::string_view kMass = "mass_kg";
inline constexpr std::string_view kLawReset = "law_reset";
inline constexpr std::string_view kFaultClear = "fault_clear";
inline constexpr std::string_view kFaultRaised = "fault_raised";
inline constexpr std::string_view kRampFrozen = "ramp_frozen";
}  // namespace col

// The level-of-assistance request the law had when a tick began.
struct LoaRequest {
  double target = 0.0;
  double rate_per_s = 0.0;
};

// What else the law saw at a tick boundary (the columns above, from param_version on).
struct LawEvents {
  std::uint64_t param_version = 1;
  double mass_kg = controller::Controller::kDefaultBodyMassKg;
  bool law_reset = false;
  bool fault_clear = false;
  controller::Fault fault_raised = controller::Fault::kNone;
  bool ramp_frozen = false;
};

// The columns the daemon records, in this order (each addition after the earlier ones, so
// scripts that count columns of older logs still find them). No hip_vel_* or
// heel_strike_*: on the device the law differentiates and the detector runs.
inline constexpr std::array<std::string_view, 23> kRecordColumns = {
    col::kTime,           col::kDt,
    col::kThigh[0],       col::kThigh[1],
    col::kTorso,          col::kAccelNormal[0],
    col::kAccelNormal[1], col::kAccelVerticalTorso,
    col::kThighValid[0],  col::kThighValid[1],
    col::kTorsoValid,     col::kEstop,
    col::kTauCmd[0],      col::kTauCmd[1],
    col::kLoaTarget,      col::kLoaRate,
    col::kParamVersion,   col::kMass,
    col::kLawReset,       col::kFaultClear,
    col::kFaultRaised,    col::kRampFrozen,
    col::kLimit};

// Upper bound of one formatted row: 13 doubles of at most 24 characters, a version of at
// most 20 digits, a fault and a limit number of at most 5 each, 7 flags, 22 commas and a
// newline.
inline constexpr std::size_t kMaxRecordRowChars = 13 * 24 + 20 + 2 * 5 + 7 + 22 + 1;

// The sidecar of a log: the log's path with ".params.jsonl" appended.
inline constexpr std::string_view kParamsSidecarSuffix = ".params.jsonl";

// Writes the preamble and the header line into buf: a comment naming the format, the
// loop rate the law's filters were designed for ("# rate_hz=250": the replay builds its
// controller at exactly this rate, which the time stamps' jitter would blur), then the
// column names. Returns the length, or 0 if cap is too small (512 is enough).
inline std::size_t FormatRecordHeader(double rate_hz, char* buf, std::size_t cap) noexcept {
  constexpr std::string_view kIntro = "# exotune replay log (app/design/REPLAY.md)\n# rate_hz=";
  std::size_t n = 0;
  if (cap < kIntro.size() + 32) return 0;
  for (char c : kIntro) buf[n++] = c;
  n = static_cast<std::size_t>(std::to_chars(buf + n, buf + cap, rate_hz).ptr - buf);
  buf[n++] = '\n';
  for (std::size_t i = 0; i < kRecordColumns.size(); ++i) {
    const std::string_view name = kRecordColumns[i];
    if (n + name.size() + 1 > cap) return 0;
    for (char c : name) buf[n++] = c;
    buf[n++] = i + 1 < kRecordColumns.size() ? ',' : '\n';
  }
  return n;
}

// Formats one tick: the inputs the law got, the dt it was called with, the LoA request in
// effect before the tick, what else it was given (events), and the torques it commanded
// with the limit code it reported.
// time_s is in.t_us in seconds (any epoch; the replay only uses differences). Returns the
// row length (with its newline), or 0 if cap < kMaxRecordRowChars.
// @note real-time safe.
inline std::size_t FormatRecordRow(const controller::ControllerInput& in, double dt_s,
                                   const LoaRequest& loa, const LawEvents& events,
                                   const controller::ControllerOutput& out, char* buf,
                                   std::size_t cap) noexcept {
  if (cap < kMaxRecordRowChars) return 0;
  char* p = buf;
  char* const end = buf + cap;
  auto num = [&](double v) {
    p = std::to_chars(p, end, v).ptr;
    *p++ = ',';
  };
  auto flag = [&](bool b) {
    *p++ = b ? '1' : '0';
    *p++ = ',';
  };
  num(static_cast<double>(in.t_us) * 1e-6);
  num(dt_s);
  num(in.thigh[0].angle_rad);
  num(in.thigh[1].angle_rad);
  num(in.torso.angle_rad);
  num(in.thigh[0].accel_normal_mps2);
  num(in.thigh[1].accel_normal_mps2);
  num(in.torso.accel_vertical_mps2);
  flag(in.thigh[0].valid);
  flag(in.thigh[1].valid);
  flag(in.torso.valid);
  flag(in.estop);
  num(out.side[0].tau_cmd_Nm);
  num(out.side[1].tau_cmd_Nm);
  num(loa.target);
  num(loa.rate_per_s);
  auto integer = [&](std::uint64_t v) {
    char digits[20];
    int k = 0;
    do {
      digits[k++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v != 0 && k < 20);
    while (k > 0) *p++ = digits[--k];
    *p++ = ',';
  };
  integer(events.param_version);
  num(events.mass_kg);
  flag(events.law_reset);
  flag(events.fault_clear);
  integer(static_cast<std::uint64_t>(events.fault_raised));
  flag(events.ramp_frozen);
  integer(static_cast<std::uint64_t>(out.limit));
  p[-1] = '\n';
  return static_cast<std::size_t>(p - buf);
}

// One line of the sidecar (with its newline): a parameter set the law was given, e.g.
//   {"version":2,"t_s":12.344,"crossfade_s":0.5,"schema_hash":"74730a3499c8f741",
//    "params":{"gait.k_ext.left":1.2,...}}
// version: what the log's param_version column says from the tick it was applied on;
// t_s: that tick's time_s (omitted, t_s < 0, for the set the recording started with);
// crossfade_s: 0 applied at once, else the duration of the linear cross-fade from the set
// in use (ParamCrossfade). Values in SI units, the shortest form that reads back exactly.
// Returns the length, or 0 if cap < kMaxParamRecordChars.
inline constexpr std::size_t kMaxParamRecordChars = 160 + controller::kParamCount * (64 + 26);
inline std::size_t FormatParamRecord(std::uint64_t version, double t_s, double crossfade_s,
                                     const controller::ParamSet& params, char* buf,
                                     std::size_t cap) noexcept {
  if (cap < kMaxParamRecordChars) return 0;
  char* p = buf;
  char* const end = buf + cap;
  auto text = [&](std::string_view s) {
    for (char c : s) *p++ = c;
  };
  text("{\"version\":");
  p = std::to_chars(p, end, version).ptr;
  if (t_s >= 0.0) {
    text(",\"t_s\":");
    p = std::to_chars(p, end, t_s).ptr;
  }
  text(",\"crossfade_s\":");
  p = std::to_chars(p, end, crossfade_s).ptr;
  text(",\"schema_hash\":\"");
  constexpr char kHex[] = "0123456789abcdef";
  for (int shift = 60; shift >= 0; shift -= 4)
    *p++ = kHex[(controller::kSchemaHash >> static_cast<unsigned>(shift)) & 0xF];
  text("\",\"params\":{");
  for (std::size_t i = 0; i < controller::kParamCount; ++i) {
    if (i > 0) *p++ = ',';
    *p++ = '"';
    text(controller::kParamTable[i].name);
    text("\":");
    p = std::to_chars(p, end, params.values[i]).ptr;
  }
  text("}}\n");
  return static_cast<std::size_t>(p - buf);
}

}  // namespace exotune::replay
