// The replay loop: the same pure law as on the device, fed one log row per tick, and the
// output CSV with every intermediate of the law (app/design/REPLAY.md).
//
// How a row becomes a tick (the daemon does the same, so a replay is bit-for-bit):
//  - t_us = round((time_s - first time_s) * 1e6), plus the settling ticks' span (below);
//    every sample given as valid is stamped t_us (fresh), *_valid = 0 holds the last one;
//  - dt_s is the row's dt_s column when the log has one, else 1 / rate_hz;
//  - the controller is built at the log's rate (rounded to 1 mHz, so 250 Hz is 250.0);
//  - the level of assistance is requested once, before the first tick, at the fastest
//    rate the parameters allow (output.loa_rate_max): it ramps from 0 as on the device.
//    A log with loa_target and loa_rate_per_s columns (the daemon writes them) instead
//    has RequestLoa(target, rate) called before row 0 and before every row whose pair
//    differs from the row before, as the daemon applies requests at tick boundaries;
//    RunOptions::loa is then not used.
//    With `settle`, the first row is held for as many ticks as the ramp needs (plus 1 s
//    for the filters) before row 0, and those ticks are not written.
//  - with nan_as_fault, a NaN in a hip_vel_* column latches "non-finite sensor value"
//    before the tick (the law itself latches on non-finite IMU values).
//  - what else the daemon gave the law (replay_log.hpp, the columns from param_version
//    on) is given to it before the row's tick, in the daemon's order: law_reset
//    (Reset), fault_raised (RaiseFault), ramp_frozen (FreezeRamp), fault_clear
//    (ClearFault), mass_kg (SetBodyMass where it changes; row 0's replaces
//    RunOptions::mass_kg), a parameter change of RunOptions::param_changes (at once or
//    through the daemon's cross-fade, param_crossfade.hpp), the level request, then the
//    cross-fade's step (every tick).
//
// Setup (constructors) may allocate and throw std::invalid_argument; Step does neither.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exotune/controller/controller.hpp>
#include <string>
#include <vector>

#include "param_crossfade.hpp"
#include "replay_input.hpp"
#include "replay_number.hpp"
#include "replay_params.hpp"

namespace exotune::replay {

struct RunOptions {
  double mass_kg = controller::Controller::kDefaultBodyMassKg;
  double loa = 1.0;     // level of assistance requested before the first tick [0, 1]
                        // (not used when the log has the loa_target/loa_rate_per_s columns)
  bool settle = false;  // start row 0 at the requested level (hold the first row first)
  // Parameter sets to apply before given rows, in row order (ResolveParamSchedule); the
  // constructor's params are the set of row 0. nullptr or empty: none. Must outlive the
  // Replay.
  const std::vector<ParamChange>* param_changes = nullptr;
};

class Replay {
 public:
  // Throws std::invalid_argument for a mass or level the controller refuses, or an
  // invalid parameter set (naming the parameter).
  Replay(const InputLog& log, const controller::ParamSet& params, const RunOptions& options);

  std::size_t rows() const { return log_->rows; }
  std::size_t settle_ticks() const { return settle_ticks_; }
  const controller::Controller& controller() const { return controller_; }

  // Tick the law over row i. Rows must be stepped in order 0, 1, ..., rows() - 1.
  // @note no allocation, no exceptions.
  const controller::ControllerOutput& Step(std::size_t i) noexcept {
    const InputLog& g = *log_;
    const auto t_us = static_cast<std::uint64_t>(std::llround((g.time_s[i] - g.time_s[0]) * 1e6)) +
                      settle_span_us_;
    Fill(i, t_us);
    const double dt_s = g.dt_s.empty() ? dt_s_ : g.dt_s[i];
    // What the daemon gave the law since the last tick, in its order.
    if (!g.law_reset.empty() && g.law_reset[i] != 0) controller_.Reset();
    if (!g.hip_vel_rad_s[0].empty() || !g.hip_vel_rad_s[1].empty()) {
      for (std::size_t s = 0; s < 2; ++s) {
        if (std::isnan(in_.hip_vel_rad_s[s]) && !g.hip_vel_rad_s[s].empty())
          controller_.RaiseFault(controller::Fault::kNonFiniteInput);
      }
    }
    if (!g.fault_raised.empty() && g.fault_raised[i] != 0.0)
      controller_.RaiseFault(static_cast<controller::Fault>(g.fault_raised[i]));
    if (!g.ramp_frozen.empty()) controller_.FreezeRamp(g.ramp_frozen[i] != 0);
    if (!g.fault_clear.empty() && g.fault_clear[i] != 0) controller_.ClearFault();
    if (!g.mass_kg.empty() && i > 0 && g.mass_kg[i] != g.mass_kg[i - 1])
      controller_.SetBodyMass(g.mass_kg[i]);
    if (next_change_ < changes_size_ && (*changes_)[next_change_].row == i) {
      const ParamChange& c = (*changes_)[next_change_++];
      if (c.crossfade_s > 0.0) {
        fade_.Begin(*c.params, c.crossfade_s);
      } else {
        fade_.ApplyAtOnce(*c.params, &controller_);
      }
    }
    // The log's LoA request, applied at the tick boundary when it changes (the daemon
    // also supervises before it applies commands, so a fault raised above refuses it),
    // before the cross-fade's step as the daemon does: the law clamps the rate to the
    // blend the daemon's law had when asked (and reports limit 98 while it ramps).
    if (!g.loa_target.empty() && (i == 0 || g.loa_target[i] != g.loa_target[i - 1] ||
                                  g.loa_rate_per_s[i] != g.loa_rate_per_s[i - 1])) {
      controller_.RequestLoa(g.loa_target[i], g.loa_rate_per_s[i]);
    }
    fade_.Step(dt_s, &controller_);
    out_ = controller_.Tick(in_, dt_s);
    return out_;
  }

 private:
  void Fill(std::size_t i, std::uint64_t t_us) noexcept {
    const InputLog& g = *log_;
    in_.t_us = t_us;
    for (std::size_t s = 0; s < 2; ++s) {
      auto& th = in_.thigh[s];
      th.angle_rad = g.thigh_rad[s][i];
      th.accel_normal_mps2 = g.accel_normal_mps2[s][i];
      th.valid = g.thigh_valid[s].empty() || g.thigh_valid[s][i] != 0;
      th.t_sample_us = t_us;
      in_.hip_vel_rad_s[s] = g.hip_vel_rad_s[s].empty() ? controller::kNaN : g.hip_vel_rad_s[s][i];
      in_.heel_strike[s] = g.heel_strike[s].empty() ? std::int8_t{-1} : g.heel_strike[s][i];
    }
    in_.torso.angle_rad = g.torso_rad[i];
    in_.torso.accel_vertical_mps2 = g.accel_vertical_torso_mps2[i];
    in_.torso.valid = g.torso_valid.empty() || g.torso_valid[i] != 0;
    in_.torso.t_sample_us = t_us;
    in_.estop = !g.estop.empty() && g.estop[i] != 0;
  }

  const InputLog* log_;
  controller::Controller controller_;
  double dt_s_;
  std::size_t settle_ticks_ = 0;
  std::uint64_t settle_span_us_ = 0;
  ParamCrossfade fade_;
  const std::vector<ParamChange>* changes_ = nullptr;
  std::size_t changes_size_ = 0, next_change_ = 0;
  controller::ControllerInput in_{};
  controller::ControllerOutput out_{};
};

// Output format ---------------------------------------------------------------------------

// Every output column, once (STYLE.md R5). v(base, side, unit, value) with side 0 = _l,
// 1 = _r, -1 = shared; the column is named base[_l|_r]unit; value is a double, a bool
// (written 0/1) or a Fault (written as its stable number).
template <class V>
void VisitOutputColumns(const controller::ControllerOutput& o, V&& v) {
  for (int s = 0; s < 2; ++s) {
    const controller::SideOutput& so = o.side[static_cast<std::size_t>(s)];
    v("hip", s, "_rad", so.hip_rad);
    v("hip_vel", s, "_rad_s", so.hip_vel_rad_s);
    v("tau_ext", s, "_Nm_per_kg", so.tau_ext);
    v("tau_flex", s, "_Nm_per_kg", so.tau_flex);
    v("eta_ext", s, "", so.eta_ext);
    v("eta_flex", s, "", so.eta_flex);
    v("tau_gait", s, "_Nm_per_kg", so.tau_gait);
    v("tau_sts", s, "_Nm_per_kg", so.tau_sts);
    v("eta_sts_vel", s, "", so.eta_sts_vel);
    v("eta_sts_torso", s, "", so.eta_sts_torso);
    v("tau_sts_mod", s, "_Nm_per_kg", so.tau_sts_mod);
    v("alpha", s, "", so.alpha);
    v("attenuation", s, "", so.attenuation);  // 1 - lambda * alpha
    v("tau_gait_mod", s, "_Nm_per_kg", so.tau_gait_mod);
    v("tau_act", s, "_Nm_per_kg", so.tau_act);
    v("tau_scaled", s, "_Nm", so.tau_scaled_Nm);
    v("tau_filtered", s, "_Nm", so.tau_filtered_Nm);
    v("tau_cmd", s, "_Nm", so.tau_cmd_Nm);
    v("heel_strike", s, "", so.heel_strike);
    v("limit", s, "", so.limit);
  }
  v("theta_diff", -1, "_rad", o.theta_diff_rad);
  v("theta_diff_vel", -1, "_rad_s", o.theta_diff_vel_rad_s);
  v("beta_raw", -1, "", o.beta_raw);
  v("beta", -1, "", o.beta);
  v("quiet_time", -1, "_s", o.quiet_time_s);
  v("loa", -1, "", o.loa);
  v("loa_target", -1, "", o.loa_target);
  v("fault_gain", -1, "", o.fault_gain);
  v("fault", -1, "", o.fault);
  v("limit", -1, "", o.limit);
}

// The output header names, time_s first.
std::vector<std::string> OutputColumnNames();

// How numbers are written: the shortest form that reads back to the same double
// (std::to_chars; the default), or rounded to `decimals` decimals with trailing zeros
// dropped (about 4x faster, and smaller files).
struct NumberFormat {
  int decimals = -1;       // -1: exact; 0..12: fixed decimals
  std::uint64_t unit = 1;  // 10^decimals
  double scale = 1.0;      // 10^decimals
  static NumberFormat Exact() { return {}; }
  static NumberFormat Decimals(int n);
};

// Each writes one number or flag followed by ','; returns the end. The caller provides
// room (kMaxNumberChars per number, and kShortestRoom at p: the fast formatter stores a
// fixed-size block, replay_number.hpp). @note no allocation.
inline constexpr std::size_t kMaxNumberChars = 26;
char* WriteExact(char* p, double v) noexcept;
char* WriteFixed(char* p, double v, const NumberFormat& f) noexcept;
inline char* WriteNumber(char* p, double v, const NumberFormat& f) noexcept {
  return f.decimals < 0 ? WriteExact(p, v) : WriteFixed(p, v, f);
}
char* WriteInteger(char* p, std::uint32_t v) noexcept;
inline char* WriteBit(char* p, bool b) noexcept {
  *p++ = b ? '1' : '0';
  *p++ = ',';
  return p;
}

// Where the previous row's numbers were written, per column, so a repeated value is
// copied rather than formatted again. Valid while the previous row's text stays where it
// was written, immediately before the next row: start a fresh one with every buffer.
struct OutputRowCache {
  struct Number {
    std::uint64_t bits = 0;
    const char* text = nullptr;  // nullptr: none yet
    std::uint32_t len = 0;       // with its ','
  };
  std::array<Number, 64> numbers{};
};

// One output row (time_s, always exact, and every intermediate) with its newline; the
// bytes are the same with or without a cache. Room: kMaxOutputRowChars (it includes the
// fixed-size blocks' slack).
inline constexpr std::size_t kMaxOutputRowChars = 64 * kMaxNumberChars;
char* FormatOutputRow(char* p, double time_s, const controller::ControllerOutput& o,
                      const NumberFormat& f, OutputRowCache* cache = nullptr) noexcept;

// A CSV file written through a large buffer. Throws std::runtime_error on I/O errors.
class CsvWriter {
 public:
  explicit CsvWriter(const std::string& path);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void SetFormat(const NumberFormat& f) { format_ = f; }
  void Header(const std::vector<std::string>& names);
  // Make room for a row of at most max_chars characters.
  void Reserve(std::size_t max_chars) {
    if (static_cast<std::size_t>(end_ - p_) < max_chars) Flush();
  }
  void Number(double v) { p_ = WriteNumber(p_, v, format_); }
  void Exact(double v) { p_ = WriteExact(p_, v); }  // whatever the format
  void Bit(bool b) { p_ = WriteBit(p_, b); }
  void EndRow() { p_[-1] = '\n'; }
  void OutputRow(double time_s, const controller::ControllerOutput& o) {
    Reserve(kMaxOutputRowChars);
    p_ = FormatOutputRow(p_, time_s, o, format_);
  }
  void Write(const char* data, std::size_t n);  // raw bytes, e.g. rows formatted elsewhere
  void Flush();
  void Close();  // flush and close, reporting errors (the destructor only closes)

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  NumberFormat format_;
  std::vector<char> buf_;
  char* p_;
  char* end_;
};

}  // namespace exotune::replay
