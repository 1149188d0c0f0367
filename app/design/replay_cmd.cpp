// Replay (issue 8): in progress.
#include <cstdio>

#include "commands.hpp"

namespace exotune::design_cli {
int RunReplay(int, char**) {
  std::fprintf(stderr, "exotune-design replay: not built yet (issue 8 in progress)\n");
  return 2;
}
}  // namespace exotune::design_cli
