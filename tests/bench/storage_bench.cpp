// exotune-storage-bench: the storage figures of issue 6, one "name value" line each on
// standard output (details on standard error):
//   storage.profile_save_p50_us        median SaveProfile latency (synchronous=FULL)
//   storage.profile_save_p99_us        99th percentile
//   storage.recording_rate_x_realtime  how many times faster than real time a 250 Hz
//                                      two-sided telemetry stream is stored (SessionWriter)
//   storage.recording_MB_per_hour      database growth per recorded hour [10^6 bytes]
//
//   exotune-storage-bench [--dir DIR] [--saves N] [--minutes M]
// DIR should be on the disk the database will live on (fsync cost is the point); the
// default is a folder next to this executable.
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exotune/storage/session_writer.hpp>
#include <exotune/storage/store.hpp>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace st = exotune::storage;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(idx));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (idx - static_cast<double>(lo));
}

std::uintmax_t DbBytes(const std::string& path) {
  std::uintmax_t n = 0;
  for (const char* s : {"", "-wal"}) {
    std::error_code ec;
    const auto sz = fs::file_size(path + s, ec);
    if (!ec) n += sz;
  }
  return n;
}

// Walking telemetry: 1 Hz gait, sensor-like noise (angle 0.5 mrad, velocity 10 mrad/s,
// measured torque 50 mN·m), heel strikes once per stride and side.
std::vector<st::TelemetrySample> Walking(std::size_t n, double rate_hz) {
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::vector<st::TelemetrySample> out(n);
  const auto per_stride = static_cast<std::size_t>(rate_hz);
  for (std::size_t i = 0; i < n; ++i) {
    auto& s = out[i];
    const double t = static_cast<double>(i) / rate_hz;
    s.t_us = static_cast<std::int64_t>(std::llround(t * 1e6));
    for (int side = 0; side < 2; ++side) {
      const double ph = 2.0 * M_PI * t + (side ? M_PI : 0.0);
      auto& d = s.side[static_cast<std::size_t>(side)];
      d.hip_rad = static_cast<float>(0.35 * std::sin(ph) + 0.1) + 0.0005f * noise(rng);
      d.hip_vel_rad_s = static_cast<float>(0.35 * 2.0 * M_PI * std::cos(ph)) + 0.01f * noise(rng);
      d.tau_cmd_Nm = static_cast<float>(-8.0 * std::sin(ph) + 3.0 * std::cos(2.0 * ph));
      d.tau_meas_Nm = d.tau_cmd_Nm + 0.05f * noise(rng);
      d.power_W = d.tau_meas_Nm * d.hip_vel_rad_s;
      d.alpha = 0.0f;
    }
    s.beta = 0.02f;
    s.loa = 0.6f;
    s.heel_strike =
        static_cast<std::uint8_t>((i % per_stride == 0 ? st::kHeelStrikeLeft : 0) |
                                  (i % per_stride == per_stride / 2 ? st::kHeelStrikeRight : 0));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string dir = (fs::path(argv[0]).parent_path() / "storage-bench-tmp").string();
  int saves = 1000;
  double minutes = 60.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--dir")) dir = argv[i + 1];
    if (!std::strcmp(argv[i], "--saves")) saves = std::max(10, std::atoi(argv[i + 1]));
    if (!std::strcmp(argv[i], "--minutes")) minutes = std::max(0.1, std::atof(argv[i + 1]));
  }
  try {
    fs::create_directories(dir);
    const std::string path =
        (fs::path(dir) / ("bench-" + std::to_string(::getpid()) + ".db")).string();
    auto cleanup = [&] {
      for (const char* s : {"", "-wal", "-shm"}) fs::remove(path + s);
    };
    cleanup();

    // Profile saves: each a new version of one participant, every parameter stored.
    std::vector<double> lat_us;
    {
      auto store = st::Store::Open(path);
      st::NewParticipant p;
      p.code = "B01";
      p.body_mass_kg = 70.0;
      store.AddParticipant(p);
      std::optional<int> latest;
      const int warmup = 20;
      for (int i = 0; i < saves + warmup; ++i) {
        st::SaveProfileRequest r;
        r.participant_code = "B01";
        r.params = exotune::controller::ParamSet::Defaults();
        r.params[exotune::controller::ParamId::kGaitKExtLeft] = 1.0 + 0.001 * (i % 1000);
        r.based_on_version = latest;
        r.author = "bench";
        r.feedback_note = "bench save";
        const auto t0 = Clock::now();
        latest = store.SaveProfile(r).version;
        const auto t1 = Clock::now();
        if (i >= warmup)
          lat_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      }
    }
    cleanup();

    // Recording: a 250 Hz two-sided stream through the SessionWriter, as the console does.
    constexpr double kRateHz = 250.0;
    const auto n = static_cast<std::size_t>(minutes * 60.0 * kRateHz);
    const auto samples = Walking(n, kRateHz);
    double elapsed_s = 0.0;
    std::uintmax_t before = 0, after = 0;
    {
      auto store = st::Store::Open(path);
      st::NewParticipant p;
      p.code = "B01";
      p.body_mass_kg = 70.0;
      store.AddParticipant(p);
      const auto session =
          store.StartSession({"B01", st::SessionKind::kAcclimation, "bench", "bench", {}, {}});
      sqlite3_wal_checkpoint_v2(store.handle(), nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr,
                                nullptr);
      before = DbBytes(path);
      const auto t0 = Clock::now();
      {
        st::SessionWriter w(&store, session.id, kRateHz);
        for (const auto& s : samples) w.Record(s);
        if (!w.Flush()) throw std::runtime_error("recording failed: " + w.status().last_error);
      }
      elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
      sqlite3_wal_checkpoint_v2(store.handle(), nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr,
                                nullptr);
      after = DbBytes(path);
    }
    cleanup();

    const double recorded_s = static_cast<double>(n) / kRateHz;
    const double mb_per_hour = static_cast<double>(after - before) / 1e6 * (3600.0 / recorded_s);
    std::fprintf(stderr,
                 "[storage bench] %d profile saves (%zu parameters each) in %s; recorded "
                 "%.0f s of 250 Hz two-sided telemetry in %.2f s, database grew %.2f MB\n",
                 saves, exotune::controller::kParamCount, dir.c_str(), recorded_s, elapsed_s,
                 static_cast<double>(after - before) / 1e6);
    std::printf("storage.profile_save_p50_us %.1f\n", Percentile(lat_us, 0.50));
    std::printf("storage.profile_save_p99_us %.1f\n", Percentile(lat_us, 0.99));
    std::printf("storage.recording_rate_x_realtime %.1f\n", recorded_s / elapsed_s);
    std::printf("storage.recording_MB_per_hour %.2f\n", mb_per_hour);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "exotune-storage-bench: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
