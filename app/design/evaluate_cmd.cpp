// exotune-design evaluate: the paper's Table I for a parameter file over normative data.
// exotune-design params: the parameter table, as markdown (for the README) or JSON.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <exotune/controller/evaluator.hpp>
#include <exotune/io/normative_csv.hpp>
#include <exotune/io/param_file.hpp>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "report.hpp"

namespace exotune::design_cli {
namespace ctl = exotune::controller;

int RunEvaluate(int argc, char** argv) {
  CLI::App app{"Run the law over normative data and print the paper's Table I", "evaluate"};
  std::string params_file;
  std::string data_dir = DefaultDataDir();
  bool json = false;
  ctl::EvalOptions opt;
  app.add_option("--params", params_file,
                 "parameter file (JSON); default: the shipped default profile");
  app.add_option("--data", data_dir, "folder of normative CSV files")->capture_default_str();
  app.add_option("--mass", opt.body_mass_kg, "body mass [kg]")
      ->capture_default_str()
      ->check(CLI::Range(20.0, 250.0));
  app.add_option("--loa", opt.loa, "level of assistance [0, 1]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--rate", opt.rate_hz, "loop rate [Hz]")
      ->capture_default_str()
      ->check(CLI::Range(50.0, 2000.0));
  app.add_option("--strides", opt.strides, "cycles played per activity")
      ->capture_default_str()
      ->check(CLI::Range(2, 100));
  app.add_flag("--json", json, "machine-readable output");
  bool curves = false;
  app.add_flag("--curves", curves,
               "with --json: each activity's phase-averaged curves (left side, the bins the "
               "SIMs are computed over: phase, exo torque and power, biological moment and "
               "power, per kg)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const ParamsChoice pc = LoadParamsOrDefault(params_file);
  std::vector<std::string> skipped;
  const auto activities = io::ReadNormativeDir(data_dir, &skipped);
  const auto results = ctl::Evaluate(pc.params, activities, opt);
  if (json) {
    std::cout << ResultsJson(results, curves).dump(2) << "\n";
  } else {
    std::printf("Parameters: %s   data: %s   mass %.0f kg, LoA %.2f, %.0f Hz\n", pc.source.c_str(),
                data_dir.c_str(), opt.body_mass_kg, opt.loa, opt.rate_hz);
    PrintTableI(results, /*with_paper=*/false);
    for (const auto& s : skipped) std::printf("(skipped %s)\n", s.c_str());
  }
  return 0;
}

int RunParams(int argc, char** argv) {
  CLI::App app{"Print the parameter table", "params"};
  bool json = false;
  app.add_flag("--json", json, "JSON instead of markdown");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (json) {
    nlohmann::json j;
    j["schema_hash"] = io::SchemaHashHex();
    for (const auto& s : ctl::kParamTable) {
      j["params"].push_back({{"name", s.name},
                             {"group", ctl::kParamGroupNames[static_cast<int>(s.group)]},
                             {"unit", s.unit},
                             {"display_unit", s.display_unit},
                             {"display_scale", s.display_scale},
                             {"min", s.min},
                             {"max", s.max},
                             {"default", s.default_value},
                             {"live", s.live},
                             {"doc", s.doc}});
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("Schema hash `%s`, %zu parameters. Values shown in display units.\n\n",
              io::SchemaHashHex().c_str(), ctl::kParamCount);
  std::printf("| name | unit | min | max | default | while assisting | meaning |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
  int group = -1;
  for (const auto& s : ctl::kParamTable) {
    if (static_cast<int>(s.group) != group) {
      group = static_cast<int>(s.group);
      std::printf("| **%s** | | | | | | |\n", std::string(ctl::kParamGroupNames[group]).c_str());
    }
    const int d = s.decimals;
    std::printf("| `%s` | %s | %.*f | %.*f | %.*f | %s | %s |\n", std::string(s.name).c_str(),
                std::string(s.display_unit).c_str(), d, s.min * s.display_scale, d,
                s.max * s.display_scale, d, s.default_value * s.display_scale,
                s.live ? "yes" : "no (stopped only)", std::string(s.doc).c_str());
  }
  return 0;
}

}  // namespace exotune::design_cli
