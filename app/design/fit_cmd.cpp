// Phase-1 fit (issue 3): in progress.
#include <cstdio>

#include "commands.hpp"

namespace exotune::design_cli {
static int NotYet(const char* what) {
  std::fprintf(stderr, "exotune-design %s: not built yet (issue 3 in progress)\n", what);
  return 2;
}
int RunFit(int, char**) { return NotYet("fit"); }
int RunFitSts(int, char**) { return NotYet("fit-sts"); }
int RunCrossval(int, char**) { return NotYet("crossval"); }
}  // namespace exotune::design_cli
