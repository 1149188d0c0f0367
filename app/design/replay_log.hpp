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
// Optional, together, written by the daemon: the level-of-assistance request in effect at
// the tick boundary (target, unitless in [0, 1]; ramp rate [1/s], > 0). The replay calls
// RequestLoa(target, rate) before a row whose pair differs from the row before (and before
// row 0), so a level changed during a session replays bit for bit.
inline constexpr std::string_view kLoaTarget = "loa_target";
inline constexpr std::string_view kLoaRate = "loa_rate_per_s";
}  // namespace col

// The level-of-assistance request the law had when a tick began.
struct LoaRequest {
  double target = 0.0;
  double rate_per_s = 0.0;
};

// The columns the daemon records, in this order (the LoA pair last, so scripts that
// count columns of older logs still find the others). No hip_vel_* or heel_strike_*: on
// the device the law differentiates and the detector runs.
inline constexpr std::array<std::string_view, 16> kRecordColumns = {
    col::kTime,           col::kDt,
    col::kThigh[0],       col::kThigh[1],
    col::kTorso,          col::kAccelNormal[0],
    col::kAccelNormal[1], col::kAccelVerticalTorso,
    col::kThighValid[0],  col::kThighValid[1],
    col::kTorsoValid,     col::kEstop,
    col::kTauCmd[0],      col::kTauCmd[1],
    col::kLoaTarget,      col::kLoaRate};

// Upper bound of one formatted row: 12 doubles of at most 24 characters, 4 flags, 15
// commas and a newline.
inline constexpr std::size_t kMaxRecordRowChars = 12 * 24 + 4 + 15 + 1;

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
// effect before the tick, and the torques it commanded. time_s is in.t_us in seconds (any
// epoch; the replay only uses differences). Returns the row length (with its newline), or
// 0 if cap < kMaxRecordRowChars.
// @note real-time safe.
inline std::size_t FormatRecordRow(const controller::ControllerInput& in, double dt_s,
                                   const LoaRequest& loa, const controller::ControllerOutput& out,
                                   char* buf, std::size_t cap) noexcept {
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
  p[-1] = '\n';
  return static_cast<std::size_t>(p - buf);
}

}  // namespace exotune::replay
