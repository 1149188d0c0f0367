// The parameter sets a recording refers to (app/design/REPLAY.md "Parameter changes"):
// reading the sidecar LOG.params.jsonl the daemon writes beside its log (one set a line,
// FormatParamRecord in replay_log.hpp), and resolving the log's param_version column
// against it into the changes a replay applies, row by row, through the daemon's
// cross-fade (param_crossfade.hpp).
//
// Setup-time code: allocates, and throws InputError (replay_input.hpp) naming the file,
// the line and, for the log, the column.
#pragma once

#include <cstddef>
#include <cstdint>
#include <exotune/controller/params.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "replay_input.hpp"

namespace exotune::replay {

// One line of the sidecar.
struct RecordedSet {
  std::uint64_t version = 0;  // >= 1, once per file
  double t_s = -1.0;          // time_s of the tick that applied it; < 0: not given
  double crossfade_s = 0.0;   // 0: at once; else the linear cross-fade's duration
  controller::ParamSet params{};
  std::size_t line = 0;  // line of the sidecar
};

struct RecordedParams {
  std::string name;  // the file, for messages
  std::vector<RecordedSet> sets;
  const RecordedSet* Find(std::uint64_t version) const;
};

// Parse a sidecar held in memory (name: for messages). Every line is a JSON object with
// "version" (an integer >= 1, unique), "schema_hash" and "params" (every parameter of the
// table, in bounds: a full set), optionally "t_s" and "crossfade_s" (finite, >= 0;
// absent: 0). Blank lines are ignored.
RecordedParams ParseRecordedParams(std::string_view text, std::string_view name);
RecordedParams ReadRecordedParams(const std::string& path);

// A set to apply before a row's tick.
struct ParamChange {
  std::size_t row = 0;
  double crossfade_s = 0.0;
  const controller::ParamSet* params = nullptr;  // points into a RecordedParams
};

struct ParamSchedule {
  const RecordedSet* initial = nullptr;  // row 0's version
  std::vector<ParamChange> changes;      // rows where the version differs from the row before
};

// Each row's version must be in `sets` (an InputError names the log's line and column
// otherwise). `log` must have a param_version column.
ParamSchedule ResolveParamSchedule(const InputLog& log, const RecordedParams& sets);

// The rows where the log's param_version differs from the row before (none without it).
std::vector<std::size_t> ParamVersionChanges(const InputLog& log);

}  // namespace exotune::replay
