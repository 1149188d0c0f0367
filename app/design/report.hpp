// Shared pieces of the exotune-design subcommands: default paths, parameter loading,
// the Table I printer and its JSON form.
#pragma once

#include <exotune/controller/evaluator.hpp>
#include <exotune/io/param_file.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace exotune::design_cli {

// assets/normative and assets/profiles/default.json of the source tree (or of
// $EXOTUNE_ASSETS when set, for an installed layout).
std::string AssetsDir();
std::string DefaultDataDir();
std::string DefaultProfilePath();

struct ParamsChoice {
  controller::ParamSet params;
  std::string source;  // file path, or "table defaults"
};
// The given file, else the shipped default profile, else the table defaults.
ParamsChoice LoadParamsOrDefault(const std::string& path);

// The paper's published power SIM for the closest activity it reports (in-silico
// Table I ranges; in-vivo for sit-to-stand), as text; "-" if it has no counterpart.
std::string PaperSimPowerText(const std::string& activity_name);

void PrintTableI(const std::vector<controller::ActivityResult>& results, bool with_paper);
nlohmann::json ResultsJson(const std::vector<controller::ActivityResult>& results,
                           bool with_curves = false);

}  // namespace exotune::design_cli
