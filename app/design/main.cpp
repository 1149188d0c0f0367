// exotune-design: Phase-1 parameter design, evaluation and replay (command line).
#include <cstdio>
#include <cstring>
#include <exception>

#include "commands.hpp"

namespace {
void Usage() {
  std::fprintf(stderr,
               "usage: exotune-design COMMAND [options]   (COMMAND --help for its options)\n"
               "  evaluate   run the law over normative data, print the paper's Table I\n"
               "  fit        Phase-1 fit of the gait springs to normative data\n"
               "  fit-sts    fit the sit-to-stand spring and its modulations\n"
               "  crossval   leave-one-activity-out cross-validation of the fit\n"
               "  replay     run the law over a recorded sensor log\n"
               "  params     print the parameter table (markdown or --json)\n"
               "  version    print the software version\n");
}
}  // namespace

int main(int argc, char** argv) {
  using namespace exotune::design_cli;
  if (argc < 2) {
    Usage();
    return 2;
  }
  const char* cmd = argv[1];
  try {
    if (!std::strcmp(cmd, "evaluate")) return RunEvaluate(argc - 1, argv + 1);
    if (!std::strcmp(cmd, "fit")) return RunFit(argc - 1, argv + 1);
    if (!std::strcmp(cmd, "fit-sts")) return RunFitSts(argc - 1, argv + 1);
    if (!std::strcmp(cmd, "crossval")) return RunCrossval(argc - 1, argv + 1);
    if (!std::strcmp(cmd, "replay")) return RunReplay(argc - 1, argv + 1);
    if (!std::strcmp(cmd, "params")) return RunParams(argc - 1, argv + 1);
    if (!std::strcmp(cmd, "version")) {
      std::printf("exotune-design %s\n", EXOTUNE_VERSION);
      return 0;
    }
    if (!std::strcmp(cmd, "--help") || !std::strcmp(cmd, "-h")) {
      Usage();
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune-design %s: error: %s\n", cmd, e.what());
    return 1;
  }
  std::fprintf(stderr, "exotune-design: unknown command '%s'\n", cmd);
  Usage();
  return 2;
}
