// exotune-controller: the exoskeleton's 250 Hz daemon, plus bench tools for lab
// engineers (device/README.md). `exotune-controller TOOL ...` runs a tool; any other
// command line is the daemon's.
#include <cstdio>
#include <cstring>
#include <exception>

#include "tools.hpp"

namespace {

struct Tool {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};

constexpr Tool kTools[] = {
    {"can-encode", exotune::controller_cli::RunCanEncode,
     "pack one AK80-9 MIT command, print it in cansend format"},
    {"can-decode", exotune::controller_cli::RunCanDecode,
     "decode candump lines from stdin as MIT replies or commands"},
    {"mip-decode", exotune::controller_cli::RunMipDecode,
     "decode raw MicroStrain MIP bytes from stdin"},
    {"sim-rig", exotune::controller_cli::RunSimRig,
     "the simulated exoskeleton on a CAN interface and three ptys (for --can/--imu-*)"},
};

void Usage(std::FILE* to) {
  std::fprintf(to,
               "usage: exotune-controller TOOL [options]     (TOOL --help for its options)\n"
               "       exotune-controller [daemon options]   (--help-daemon)\n"
               "tools:\n");
  for (const Tool& t : kTools) std::fprintf(to, "  %-12s %s\n", t.name, t.help);
  std::fprintf(to, "  %-12s %s\n", "version", "print the software version");
}

}  // namespace

int main(int argc, char** argv) {
  const char* cmd = argc > 1 ? argv[1] : "";
  try {
    for (const Tool& t : kTools) {
      if (!std::strcmp(cmd, t.name)) return t.run(argc - 1, argv + 1);
    }
    if (!std::strcmp(cmd, "version")) {
      std::printf("exotune-controller %s\n", EXOTUNE_VERSION);
      return 0;
    }
    if (!std::strcmp(cmd, "--help") || !std::strcmp(cmd, "-h") || !std::strcmp(cmd, "help")) {
      Usage(stdout);
      return 0;
    }
    if (cmd[0] != '\0' && cmd[0] != '-') {
      std::fprintf(stderr, "exotune-controller: unknown tool '%s'\n", cmd);
      Usage(stderr);
      return 2;
    }
    return exotune::controller_cli::RunDaemon(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune-controller %s: error: %s\n", cmd, e.what());
    return 1;
  }
}
