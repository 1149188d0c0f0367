// exotune-design subcommands. Each lives in its own file; main.cpp dispatches.
// Each returns the process exit status: 0 ok, 1 failed (a clear message on stderr),
// 2 bad usage or bad input.
#pragma once

namespace exotune::design_cli {

int RunEvaluate(int argc, char** argv);  // evaluate_cmd.cpp
int RunFit(int argc, char** argv);       // fit_cmd.cpp      (fit)
int RunFitSts(int argc, char** argv);    // fit_cmd.cpp      (fit-sts)
int RunCrossval(int argc, char** argv);  // fit_cmd.cpp      (crossval)
int RunReplay(int argc, char** argv);    // replay_cmd.cpp
int RunParams(int argc, char** argv);    // evaluate_cmd.cpp (print the parameter table)

}  // namespace exotune::design_cli
