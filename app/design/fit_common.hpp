// The shared parts of exotune-design fit / fit-sts / crossval: reading and checking the
// data and the option files, default activity weights, provenance, and running one fit.
// Input errors throw design::FitInputError (exit 2); optimiser failures design::FitError
// (exit 1). Nothing is written until a fit has succeeded.
#pragma once

#include <exotune/controller/evaluator.hpp>
#include <exotune/design/fit.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace exotune::design_cli {

// What a fit fits: the gait springs (fit, crossval) or the sit-to-stand spring (fit-sts).
enum class FitTarget { kGait, kSts };

struct DataFile {
  std::string path;
  std::string sha256;
  std::uintmax_t bytes = 0;
};

struct LoadedData {
  std::string dir;
  std::vector<controller::NormativeActivity> activities;  // sorted by name
  std::vector<DataFile> files;                            // one per activity
  std::vector<std::string> skipped;                       // files not in the format
};

// Every activity CSV under dir, read strictly (io::ReadNormativeDir) and checked for
// what the reader does not catch: angles that are plausibly radians, a moment that is
// zero everywhere, duplicate names. Throws FitInputError naming the file and cause.
LoadedData LoadData(const std::string& dir);

// Default weights (documented in app/design/FIT.md): for the gait fit, each walking
// speed 1, stair ascent 5 (the most hip-demanding activity, one file against five
// walking speeds), stair descent 0.25 (extension attenuated by design), sit-to-stand
// and stand-to-sit 0 (fit-sts fits those), synthetic 0 always. For fit-sts:
// sit-to-stand 1, stand-to-sit 0 (reported, not fitted), the gait activities a tenth
// of their gait weight (the STS spring acts wherever the blend does: do no harm).
double DefaultWeight(const controller::NormativeActivity& a, FitTarget target);
// Default weights, overridden by a JSON file {"activity stem": weight, ...} when
// `weights_file` is not empty. Unknown names, non-numbers, negative or non-finite
// weights, and synthetic activities with a weight > 0 throw FitInputError.
std::vector<double> Weights(const LoadedData& data, FitTarget target,
                            const std::string& weights_file);

// Level walking: a cyclic gait activity whose file stem names walking (not stairs).
bool IsLevelWalking(const controller::NormativeActivity& a);
// The activities whose biological magnitude the law must deliver at LoA 1 (the
// objective's magnitude term): level walking for the gait fit, none for fit-sts.
std::vector<bool> MagnitudeReference(const LoadedData& data, FitTarget target);

// Bounds from the table, narrowed by a JSON file {"gait.w_ext": [min, max], ...}
// (names of free parameters: tied pairs without .left/.right).
void ApplyBoundsFile(std::vector<design::FreeParam>* free, const std::string& bounds_file);

// Adds parameters to the fitted set (--free): a comma-separated list of table groups by
// their name prefix ("blend", "descent", "output", "sts", "hs", "reset") or of single
// parameters ("output.vel_cutoff"; a per-side pair by its name without .left/.right,
// tied like the gait springs). A group leaves out output.loa_rate_max (the evaluator
// ramps at the table's fastest rate, so it has no effect) and the safety group needs
// naming parameter by parameter. Parameters already fitted are skipped; an unknown name
// throws FitInputError. Bounds are the table's (narrow them with --bounds).
void AddFreeParams(std::vector<design::FreeParam>* free, const std::string& list);

struct FitSetup {
  FitTarget target = FitTarget::kGait;
  std::string data_dir;
  std::string weights_file;  // empty: defaults
  // Base set (everything not fitted): a file, or "table" for the table defaults; empty:
  // the table defaults for fit, the shipped default profile for fit-sts.
  std::string params_file;
  std::string start_file;        // start of the fitted parameters; empty: table defaults
  std::string bounds_file;       // empty: the table's bounds
  std::string free_list;         // --free: more parameters to fit (AddFreeParams); empty: none
  design::ObjectiveTerms terms;  // coefficients of the objective's terms
  design::OptimizerSettings optimizer;
};

struct FitRun {
  LoadedData data;
  std::vector<double> weights;
  std::string params_source;
  nlohmann::json base_provenance;  // provenance of the base file (null if none)
  std::string start_source;
  design::FitProblem problem;
  design::FitResult fit;
  std::vector<controller::ActivityResult> results;  // final set, full evaluation settings
  double wall_s = 0.0;
};

// Evaluation inside the fit (fewer strides, same rate, mass, LoA and filters) and for
// the reported table (the evaluator's defaults).
controller::EvalOptions FitEvalOptions();
controller::EvalOptions ReportEvalOptions();

// Build the problem without running it (FitInputError on bad input).
FitRun PrepareFit(const FitSetup& setup);
// Run a prepared fit and evaluate the result at full settings.
void RunPreparedFit(FitRun* run, const design::OptimizerSettings& settings);

// The parameter file's provenance block.
nlohmann::json Provenance(const FitRun& run, const FitSetup& setup, const std::string& tool);
// {"activities":[{"name","sim_power","sim_torque",...}], "objective": total, "wall_s"}
nlohmann::json SummaryJson(const FitRun& run);
// Human-readable report: setup, the SIM table with the paper's values, the objective.
void PrintFitReport(const FitRun& run, const FitSetup& setup, const char* title);

// Checks that `out` can be written (its folder exists) before a long fit starts.
void CheckOutputPath(const std::string& out);

}  // namespace exotune::design_cli
