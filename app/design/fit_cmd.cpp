// exotune-design fit / fit-sts / crossval: the Phase-1 parameter design (issue 3,
// app/design/FIT.md). The optimiser is in controller/design (exotune_design); this file
// is the command line: options, exit codes, the report and the atomic output file.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exotune/io/param_file.hpp>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "fit_common.hpp"
#include "report.hpp"

namespace exotune::design_cli {
namespace ctl = exotune::controller;

namespace {

void AddCommonOptions(CLI::App& app, FitSetup& s) {
  app.add_option("--data", s.data_dir, "folder of normative CSV files")->capture_default_str();
  app.add_option("--weights", s.weights_file,
                 "JSON {\"activity file stem\": weight, ...}; others keep their default weight");
  app.add_option("--seed", s.optimizer.seed, "seed of the multi-start points")
      ->capture_default_str();
  app.add_option("--params", s.params_file,
                 "base parameter set (everything not fitted), or 'table' for the table "
                 "defaults; default: the table defaults for fit and crossval, the shipped "
                 "default profile for fit-sts");
  app.add_option("--start", s.start_file,
                 "parameter file whose values start the fit; default: the table defaults");
  app.add_option("--bounds", s.bounds_file,
                 "JSON {\"gait.w_ext\": [min, max], ...} narrowing the table's bounds (SI)");
  app.add_option("--free", s.free_list,
                 "more parameters to fit, comma-separated: table groups (blend, descent, output, "
                 "sts, hs, reset) or parameter names (output.vel_cutoff; sts.k for a pair), "
                 "within the table's bounds");
  app.add_option("--starts", s.optimizer.starts, "multi-start points")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--evals-per-start", s.optimizer.max_evals_per_start,
                 "exploration budget of each start")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--max-evals", s.optimizer.polish_max_evals,
                 "budget of the final polish; the fit fails if it has not converged by then")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--power-weight", s.terms.power,
                 "coefficient of the power-match term (not in the paper; 0 = the paper's "
                 "objective only)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--torque-weight", s.terms.torque, "coefficient of the torque-tracking term")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--sign-weight", s.terms.sign, "coefficient of the sign-mismatch term")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--magnitude-weight", s.terms.magnitude,
                 "coefficient of the magnitude term (not in the paper): the law's RMS torque "
                 "at LoA 1 against the biological moment's on level walking (fit; fit-sts has no "
                 "reference); 0 = off")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--static-weight", s.terms.static_torque,
                 "coefficient of the static-torque term (torque at zero kinematics)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app.add_flag("--static-at-basis", s.terms.static_at_basis,
               "take the static torque at the basis layer (springs before the gait/STS blend) "
               "instead of the law's output");
}

// Runs `body`, mapping exceptions to the exit codes of commands.hpp.
template <class F>
int Guarded(const char* cmd, F&& body) {
  try {
    return body();
  } catch (const design::FitInputError& e) {
    std::fprintf(stderr, "exotune-design %s: bad input: %s\n", cmd, e.what());
    return 2;
  } catch (const design::FitError& e) {
    std::fprintf(stderr, "exotune-design %s: fit failed: %s (no output written)\n", cmd, e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune-design %s: error: %s (no output written)\n", cmd, e.what());
    return 1;
  }
}

int FitCommand(int argc, char** argv, FitTarget target) {
  const char* cmd = target == FitTarget::kGait ? "fit" : "fit-sts";
  CLI::App app{target == FitTarget::kGait
                   ? "Phase-1 fit of the gait springs to normative biomechanics"
                   : "Fit the sit-to-stand spring and its modulations (against an estimated "
                     "moment)",
               cmd};
  FitSetup s;
  s.target = target;
  s.data_dir = DefaultDataDir();
  std::string out;
  bool json = false;
  AddCommonOptions(app, s);
  app.add_option("--out", out, "parameter file to write (JSON, atomically)")->required();
  app.add_flag("--json", json,
               "print {\"activities\":[...], \"objective\":..., \"wall_s\":...} instead of the "
               "table");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return Guarded(cmd, [&] {
    CheckOutputPath(out);
    FitRun run = PrepareFit(s);
    RunPreparedFit(&run, s.optimizer);
    const std::string tool = std::string("exotune-design ") + cmd;
    io::WriteJsonAtomically(out, io::ParamsToJson(run.fit.params, Provenance(run, s, tool)));
    if (json) {
      std::cout << SummaryJson(run).dump(2) << "\n";
    } else {
      PrintFitReport(run, s,
                     target == FitTarget::kGait
                         ? "exotune-design fit: Phase-1 design of the gait springs"
                         : "exotune-design fit-sts: sit-to-stand spring, against an estimated "
                           "moment (OpenCap top-down estimate, no force data)");
      std::printf("wrote %s\n", out.c_str());
    }
    return 0;
  });
}

}  // namespace

int RunFit(int argc, char** argv) { return FitCommand(argc, argv, FitTarget::kGait); }
int RunFitSts(int argc, char** argv) { return FitCommand(argc, argv, FitTarget::kSts); }

int RunCrossval(int argc, char** argv) {
  CLI::App app{"Leave-one-activity-out cross-validation of the gait fit", "crossval"};
  FitSetup s;
  s.data_dir = DefaultDataDir();
  bool json = false;
  AddCommonOptions(app, s);
  app.add_flag("--json", json, "machine-readable output");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return Guarded("crossval", [&] {
    const auto t0 = std::chrono::steady_clock::now();
    FitRun all = PrepareFit(s);
    RunPreparedFit(&all, s.optimizer);
    nlohmann::json folds = nlohmann::json::array();
    if (!json) {
      std::printf("Leave-one-activity-out cross-validation of the gait fit (seed %llu)\n",
                  static_cast<unsigned long long>(s.optimizer.seed));
      std::printf("SIM on the activity left out of the fit, beside the SIM when it is in it\n\n");
      std::printf("%-34s %7s %14s %13s %15s %14s\n", "left out", "weight", "SIM power out",
                  "SIM power in", "SIM torque out", "SIM torque in");
    }
    for (std::size_t k = 0; k < all.data.activities.size(); ++k) {
      if (all.weights[k] <= 0.0) continue;
      FitRun fold = all;
      fold.problem.weights[k] = 0.0;
      fold.weights[k] = 0.0;
      double rest = 0.0;
      for (double w : fold.problem.weights) rest += w;
      if (rest <= 0.0) continue;  // nothing left to fit
      RunPreparedFit(&fold, s.optimizer);
      const auto& out = fold.results[k];
      const auto& in = all.results[k];
      folds.push_back({{"left_out", out.name},
                       {"kind", std::string(ctl::ToString(out.kind))},
                       {"weight", all.weights[k]},
                       {"sim_power", out.sim_power},
                       {"sim_torque", out.sim_torque},
                       {"sim_power_in_fit", in.sim_power},
                       {"sim_torque_in_fit", in.sim_torque},
                       {"objective", fold.fit.objective.total}});
      if (!json) {
        std::printf("%-34s %7.2f %14.3f %13.3f %15.3f %14.3f\n", out.name.c_str(), all.weights[k],
                    out.sim_power, in.sim_power, out.sim_torque, in.sim_torque);
        std::fflush(stdout);
      }
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (json) {
      std::cout << nlohmann::json{{"folds", folds}, {"wall_s", wall}}.dump(2) << "\n";
    } else {
      std::printf("\n%zu folds, wall %.1f s\n", folds.size(), wall);
    }
    return 0;
  });
}

}  // namespace exotune::design_cli
