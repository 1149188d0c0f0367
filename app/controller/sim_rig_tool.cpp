// sim-rig: the simulated exoskeleton behind real interfaces (runtime/sim_rig.hpp), for a
// daemon in hardware mode at the bench or in the qemu guest's test
// (app/controller/README.md "sim-rig").
#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_util.hpp"
#include "firmware_profile_file.hpp"
#include "tools.hpp"

#ifdef EXOTUNE_HAVE_RUNTIME
#include "exotune/device/can_text.hpp"
#include "exotune/device/sim/pty_wire.hpp"
#include "runtime/scenario.hpp"
#include "runtime/sim_exo.hpp"
#include "runtime/sim_rig.hpp"
#endif

namespace exotune::controller_cli {

#ifndef EXOTUNE_HAVE_RUNTIME
int RunSimRig(int, char**) {
  std::fprintf(stderr, "exotune-controller sim-rig: built without the device layer\n");
  return 1;
}
#else
namespace {

std::uint64_t MonotonicUs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::uint64_t(ts.tv_sec) * 1'000'000u + std::uint64_t(ts.tv_nsec) / 1000u;
}

// DIR/NAME -> target, replacing an earlier symlink; refuses to replace anything else.
bool Link(const std::filesystem::path& dir, const char* name, const std::string& target,
          std::string* why) {
  const std::filesystem::path p = dir / name;
  std::error_code ec;
  const auto st = std::filesystem::symlink_status(p, ec);
  if (std::filesystem::exists(st) || std::filesystem::is_symlink(st)) {
    if (!std::filesystem::is_symlink(st)) {
      *why = p.string() + " exists and is not a symlink";
      return false;
    }
    std::filesystem::remove(p, ec);
  }
  std::filesystem::create_symlink(target, p, ec);
  if (ec) {
    *why = p.string() + ": " + ec.message();
    return false;
  }
  return true;
}

nlohmann::ordered_json Summary(const runtime::SimRigStats& s, double seconds) {
  nlohmann::ordered_json j;
  j["seconds"] = seconds;
  j["frames_to_motors"] = s.frames_to_motors;
  j["frames_from_motors"] = s.frames_from_motors;
  j["wire_send_failures"] = s.wire_send_failures;
  j["wire_errors"] = s.wire_errors;
  nlohmann::ordered_json motors = nlohmann::ordered_json::array();
  for (const auto& m : s.motor) {
    motors.push_back({{"commands", m.commands},
                      {"enter", m.enter},
                      {"exit", m.exit},
                      {"zero", m.zero},
                      {"max_abs_torque_Nm", m.max_abs_torque_Nm},
                      {"last_torque_Nm", m.last_torque_Nm},
                      {"last_command_s", m.last_command_s}});
  }
  j["motors"] = motors;
  nlohmann::ordered_json imus = nlohmann::ordered_json::array();
  const char* names[3] = {"left", "right", "torso"};
  for (std::size_t i = 0; i < 3; ++i) {
    imus.push_back({{"name", names[i]},
                    {"bytes_to_host", s.imu_bytes_to_host[i]},
                    {"bytes_from_host", s.imu_bytes_from_host[i]},
                    {"hung_up", s.imu_hung_up[i]}});
  }
  j["imus"] = imus;
  return j;
}

}  // namespace

int RunSimRig(int argc, char** argv) {
  CLI::App app{
      "exotune-controller sim-rig: the simulated exoskeleton on a real CAN interface and "
      "three pseudo-terminals, for a daemon in hardware mode.",
      "exotune-controller sim-rig"};
  std::string can, imu_dir, scenario, normative, profile_name = "ak80-9", profile_file;
  std::string candump, summary;
  double rate_hz = 250.0, duration_s = 0.0;
  app.add_option("--can", can, "SocketCAN interface the daemon's motors are on")->required();
  app.add_option("--imu-dir", imu_dir,
                 "folder for the IMUs' tty links: DIR/left, DIR/right, DIR/torso")
      ->required();
  app.add_option("--scenario", scenario, "scenario file (default: the built-in demo)");
  app.add_option("--normative", normative, "normative data folder");
  app.add_option("--rate", rate_hz, "IMU sample rate [Hz]: the daemon's --rate")
      ->check(kFinite)
      ->check(CLI::Range(1.0, 1000.0));
  app.add_option("--duration", duration_s, "run this long [s] (0: until SIGINT/SIGTERM)")
      ->check(kFinite)
      ->check(CLI::Range(0.0, 1e7));
  auto* profile_opt = app.add_option("--profile", profile_name, "AK80-9 firmware profile");
  app.add_option("--firmware-profile", profile_file, "AK80-9 firmware profile from a JSON file")
      ->excludes(profile_opt);
  app.add_option("--candump", candump, "log every frame here, candump -l format");
  app.add_option("--summary-json", summary, "write what the rig saw here at exit");
  if (const int rc = ParseOrExit(app, argc, argv); rc >= 0) return rc;

  std::unique_ptr<LoadedProfile> loaded;
  const device::ak80::FirmwareProfile* profile = nullptr;
  if (!profile_file.empty()) {
    std::string why;
    loaded = LoadFirmwareProfile(profile_file, &why);
    if (!loaded) {
      std::fprintf(stderr, "exotune-controller sim-rig: --firmware-profile %s\n", why.c_str());
      return 2;
    }
    profile = &loaded->profile;
  } else if (!(profile = device::ak80::FindProfile(profile_name))) {
    std::fprintf(stderr, "exotune-controller sim-rig: unknown --profile '%s'\n",
                 profile_name.c_str());
    return 2;
  }

  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGTERM);
  sigprocmask(SIG_BLOCK, &sigs, nullptr);
  const int sfd = signalfd(-1, &sigs, SFD_NONBLOCK | SFD_CLOEXEC);

  std::unique_ptr<runtime::SimExoskeleton> world;
  std::unique_ptr<device::SocketCanBus> wire;
  std::array<std::unique_ptr<device::sim::PtyWire>, 3> ptys;
  try {
    if (normative.empty()) normative = std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";
    runtime::Scenario sc = scenario.empty()
                               ? runtime::Scenario::FromText(runtime::Scenario::DefaultText(),
                                                             normative, "built-in scenario")
                               : runtime::Scenario::FromFile(scenario, normative);
    runtime::SimExoConfig cfg;
    cfg.imu_rate_hz = rate_hz;
    world = std::make_unique<runtime::SimExoskeleton>(std::move(sc), *profile, cfg);
    wire = std::make_unique<device::SocketCanBus>(can, device::SocketCanBus::Options{});
    for (auto& p : ptys) p = std::make_unique<device::sim::PtyWire>();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune-controller sim-rig: %s\n", e.what());
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(imu_dir, ec);
  const char* names[3] = {"left", "right", "torso"};
  for (std::size_t i = 0; i < 3; ++i) {
    std::string why;
    if (!Link(imu_dir, names[i], ptys[i]->slave_path(), &why)) {
      std::fprintf(stderr, "exotune-controller sim-rig: --imu-dir: %s\n", why.c_str());
      return 2;
    }
  }
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> dump(nullptr, &std::fclose);
  if (!candump.empty()) {
    dump.reset(std::fopen(candump.c_str(), "w"));
    if (!dump) {
      std::fprintf(stderr, "exotune-controller sim-rig: --candump %s: %s\n", candump.c_str(),
                   std::strerror(errno));
      return 2;
    }
  }

  runtime::SimRig rig(world.get(), wire.get(), {ptys[0].get(), ptys[1].get(), ptys[2].get()},
                      *profile);
  if (dump) {
    rig.set_observer([&](const device::CanFrame& f, bool, double t_s) {
      std::fprintf(dump.get(), "(%.6f) %s %s\n", t_s, can.c_str(),
                   device::FormatCansend(f).c_str());
    });
  }
  std::printf("READY can=%s left=%s right=%s torso=%s\n", can.c_str(),
              ptys[0]->slave_path().c_str(), ptys[1]->slave_path().c_str(),
              ptys[2]->slave_path().c_str());
  std::fflush(stdout);

  const std::uint64_t t0 = MonotonicUs();
  bool stop = false;
  while (!stop) {
    pollfd fds[5];
    nfds_t n = 0;
    fds[n++] = {sfd, POLLIN, 0};
    fds[n++] = {wire->fd(), POLLIN, 0};
    for (const auto& p : ptys) {
      if (!p->hung_up()) fds[n++] = {p->fd(), POLLIN, 0};
    }
    // Until traffic, or the next IMU sample falls due (at most 10 ms: the motors' model).
    const std::uint64_t before = MonotonicUs();
    const std::uint64_t due = world->next_sample_due_us();
    const std::uint64_t wait_us =
        due > before ? std::min<std::uint64_t>(due - before, 10'000) : (due ? 0 : 1'000);
    const timespec ts{0, long(wait_us) * 1000};
    ::ppoll(fds, n, &ts, nullptr);
    if (fds[0].revents & POLLIN) {
      signalfd_siginfo si{};
      if (::read(sfd, &si, sizeof si) == ssize_t(sizeof si)) stop = true;
    }
    const std::uint64_t now = MonotonicUs();
    rig.Pump(now);
    if (duration_s > 0 && double(now - t0) * 1e-6 >= duration_s) stop = true;
  }
  const double seconds = double(MonotonicUs() - t0) * 1e-6;
  const runtime::SimRigStats& s = rig.stats();
  std::fprintf(stderr,
               "exotune-controller sim-rig: stopped after %.1f s; %llu frames to the motors, "
               "%llu replies\n",
               seconds, static_cast<unsigned long long>(s.frames_to_motors),
               static_cast<unsigned long long>(s.frames_from_motors));
  if (!summary.empty()) {
    std::ofstream out(summary);
    out << Summary(s, seconds).dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "exotune-controller sim-rig: cannot write %s\n", summary.c_str());
      return 1;
    }
  }
  return 0;
}
#endif

}  // namespace exotune::controller_cli
