// The daemon's command line (issue 4). The loop itself is not built yet: this parses
// and checks the documented flags so scripts can rely on them, then refuses to run.
#include <cstdio>
#include <string>

#include "cli_util.hpp"
#include "tools.hpp"

namespace exotune::controller_cli {

int RunDaemon(int argc, char** argv) {
  CLI::App app{"exotune-controller: the exoskeleton's control-loop daemon.", "exotune-controller"};
  app.set_help_flag("--help-daemon", "the daemon's options");
  bool sim = false;
  std::string scenario, can, imu_left, imu_right, imu_torso, stats_json;
  double rate_hz = 250.0, duration_s = 0.0;
  app.add_flag("--sim", sim, "run the simulated exoskeleton");
  app.add_option("--scenario", scenario, "scenario file for --sim");
  app.add_option("--can", can, "SocketCAN interface of the AK80-9s");
  app.add_option("--imu-left", imu_left, "serial device of the left thigh IMU");
  app.add_option("--imu-right", imu_right, "serial device of the right thigh IMU");
  app.add_option("--imu-torso", imu_torso, "serial device of the torso IMU");
  app.add_option("--rate", rate_hz, "loop rate [Hz]")->check(CLI::Range(1.0, 1000.0));
  app.add_option("--duration", duration_s, "run this long [s], then exit cleanly");
  app.add_option("--stats-json", stats_json, "write loop statistics here at exit");
  if (argc <= 1) {
    std::fputs(app.help().c_str(), stderr);
    return 2;
  }
  if (const int rc = ParseOrExit(app, argc, argv); rc >= 0) return rc;
  std::fprintf(stderr, "exotune-controller: the control loop is not built yet (issue 4)\n");
  return 1;
}

}  // namespace exotune::controller_cli
