// evaluate and params: in progress.
#include <cstdio>

#include "commands.hpp"

namespace exotune::design_cli {
int RunEvaluate(int, char**) { return 2; }
int RunParams(int, char**) { return 2; }
}  // namespace exotune::design_cli
