// Reading a replay log (format: replay_log.hpp, app/design/REPLAY.md) into columns, with
// every check the issue asks for: required columns, monotonic time at a constant rate,
// finite values. Errors name the file line and the column.
//
// Setup-time code: allocates, and throws InputError.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "replay_memory.hpp"

namespace exotune::replay {

// A bad log. line: 1-based line of the file (0 if not about one line); column: the
// column's name (empty if not about one column). what() is the full message.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& message, std::size_t line, std::string column)
      : std::runtime_error(message), line_(line), column_(std::move(column)) {}
  std::size_t line() const { return line_; }
  const std::string& column() const { return column_; }

 private:
  std::size_t line_;
  std::string column_;
};

// Throws InputError with the message "NAME line L, column 'C': WHAT" (line 0 and an
// empty column leave their parts out).
[[noreturn]] void FailInput(std::string_view name, std::size_t line, const std::string& column,
                            const std::string& what);

struct ReadOptions {
  // false: a non-finite sensor value is an error. true: it is kept, and the replay feeds
  // it to the law as the device would (the law latches "non-finite sensor value").
  bool nan_as_fault = false;
  // Largest allowed relative deviation of one time step from the log's mean step.
  double rate_tolerance = 0.1;
};

// A log, column-major. Optional columns are empty vectors when absent.
struct InputLog {
  std::string name;  // the file, for messages
  std::size_t rows = 0;
  std::size_t first_data_line = 0;  // file line of row 0 (row i is on line first + i)
  double mean_step_s = 0.0;         // (last time - first time) / (rows - 1)
  // The loop rate: the "# rate_hz=" comment when the log has one (the daemon writes it),
  // else 1 / mean_step_s rounded to an integer when within 0.1% of one, else to 1 mHz.
  double rate_hz = 0.0;
  bool rate_declared = false;

  Column<double> time_s;
  std::array<Column<double>, 2> thigh_rad;
  Column<double> torso_rad;
  std::array<Column<double>, 2> accel_normal_mps2;  // 0 when absent (heel strikes given)
  Column<double> accel_vertical_torso_mps2;         // 9.81 when absent
  std::array<Column<double>, 2> hip_vel_rad_s;
  std::array<Column<std::int8_t>, 2> heel_strike;
  Column<double> dt_s;
  std::array<Column<std::uint8_t>, 2> thigh_valid;
  Column<std::uint8_t> torso_valid;
  Column<std::uint8_t> estop;
  std::array<Column<double>, 2> recorded_tau_cmd_Nm;
  Column<double> recorded_limit;  // the law's limit code (col::kLimit); empty when absent
  // The level-of-assistance request in effect at each tick (both or neither).
  Column<double> loa_target;
  Column<double> loa_rate_per_s;
  // What else the law was given at each tick boundary (replay_log.hpp, col::kParamVersion
  // and after); each empty when absent. param_version holds integers >= 1, fault_raised
  // 0 or a latching fault's number.
  Column<double> param_version;
  Column<double> mass_kg;
  Column<std::uint8_t> law_reset;
  Column<std::uint8_t> fault_clear;
  Column<double> fault_raised;
  Column<std::uint8_t> ramp_frozen;

  bool has_hip_vel(std::size_t side) const { return !hip_vel_rad_s[side].empty(); }
  bool has_heel_strike(std::size_t side) const { return !heel_strike[side].empty(); }
  bool has_recorded_torque() const {
    return !recorded_tau_cmd_Nm[0].empty() && !recorded_tau_cmd_Nm[1].empty();
  }
  bool has_recorded_limit() const { return !recorded_limit.empty(); }
  bool has_loa() const { return !loa_target.empty(); }
  bool has_param_version() const { return !param_version.empty(); }
  bool has_mass() const { return !mass_kg.empty(); }
  std::size_t line_of(std::size_t row) const { return first_data_line + row; }
};

// Parse a whole log held in memory. `name` is used in messages (the path).
InputLog ParseInputLog(std::string_view text, std::string_view name, const ReadOptions& options);
// Read a file and parse it (InputError also for a file that cannot be read).
InputLog ReadInputLog(const std::string& path, const ReadOptions& options);

}  // namespace exotune::replay
