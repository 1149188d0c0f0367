// Reader for the project's normative-data format (assets/normative/README.md):
// one CSV per activity, 101 phase points, degrees and N·m/kg, flexion positive.
//
// Required columns: phase, stride_time_s (or cycle_time_s), hip_angle_deg,
// hip_moment_Nm_per_kg, thigh_angle_deg, pelvis_or_torso_angle_deg. Optional:
// the *_contra_* columns and contra_foot_strike_phase (cyclic activities; without
// them the contralateral side is the same curve shifted by half a cycle). Other
// columns are ignored. Empty cells are NaN (allowed only in the moment columns).
// Errors throw std::runtime_error naming the file, row and column.
#pragma once

#include <exotune/controller/evaluator.hpp>
#include <string>
#include <vector>

namespace exotune::io {

// Kind from the file name: *stair_descent*, *ramp_descent* -> descent;
// *sit_to_stand* -> sit-to-stand; *stand_to_sit* -> stand-to-sit; else gait.
// A file whose name contains "synthetic", or that has a `synthetic` column of 1 (the
// same in every row), is marked synthetic: never fitted, never given a SIM.
controller::NormativeActivity ReadNormativeCsv(const std::string& path);

// Every *.csv in dir (and its subfolders) whose header has a `phase` column, sorted by name.
// Files that are not in the format (e.g. a time series) are skipped and listed in
// `skipped` with the reason. Throws if dir has no usable file.
std::vector<controller::NormativeActivity> ReadNormativeDir(
    const std::string& dir, std::vector<std::string>* skipped = nullptr);

}  // namespace exotune::io
