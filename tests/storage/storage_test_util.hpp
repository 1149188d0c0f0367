// Shared helpers of the storage tests: temporary folders, file bytes, small factories.
#pragma once

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <exotune/storage/store.hpp>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace exotune::storage::testing {

namespace fs = std::filesystem;

// A fresh folder under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "exotune-storage-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

inline std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

// A deterministic wall clock: starts at 2025-03-01 and advances 1 ms per call.
inline std::function<std::int64_t()> FakeClock() {
  auto t = std::make_shared<std::int64_t>(1740787200000000);
  return [t] { return *t += 1000; };
}

inline OpenOptions TestOptions() {
  OpenOptions o;
  o.clock_us = FakeClock();
  return o;
}

inline NewParticipant MakeParticipant(const std::string& code, double mass_kg = 72.5) {
  NewParticipant p;
  p.code = code;
  p.body_mass_kg = mass_kg;
  p.height_m = 1.74;
  return p;
}

inline SaveProfileRequest MakeSave(const std::string& code, std::optional<int> based_on,
                                   double k_ext_left = 1.2, const std::string& author = "alice") {
  SaveProfileRequest r;
  r.participant_code = code;
  r.params = controller::ParamSet::Defaults();
  r.params[controller::ParamId::kGaitKExtLeft] = k_ext_left;
  r.based_on_version = based_on;
  r.author = author;
  r.feedback_note = "k_ext.left " + std::to_string(k_ext_left);
  return r;
}

// Run SQL on a file with a plain SQLite connection (no exotune logic involved).
inline void RawExec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << msg;
}

inline std::int64_t RawInt(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sql;
  std::int64_t v = -1;
  if (sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  return v;
}

// Synthetic two-sided walking telemetry at rate_hz: 1 Hz gait, sensor-like noise.
inline std::vector<TelemetrySample> MakeWalking(std::size_t n, double rate_hz = 250.0,
                                                std::int64_t t0_us = 1000000, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 1.0f);
  std::vector<TelemetrySample> out(n);
  const double dt = 1.0 / rate_hz;
  for (std::size_t i = 0; i < n; ++i) {
    auto& s = out[i];
    const double t = static_cast<double>(i) * dt;
    s.t_us = t0_us + static_cast<std::int64_t>(std::llround(t * 1e6));
    for (int side = 0; side < 2; ++side) {
      const double ph = 2.0 * M_PI * 1.0 * t + (side ? M_PI : 0.0);
      auto& d = s.side[static_cast<std::size_t>(side)];
      d.hip_rad = static_cast<float>(0.35 * std::sin(ph) + 0.1) + 0.0005f * noise(rng);
      d.hip_vel_rad_s = static_cast<float>(0.35 * 2.0 * M_PI * std::cos(ph)) + 0.01f * noise(rng);
      d.tau_cmd_Nm = static_cast<float>(-8.0 * std::sin(ph) + 3.0 * std::cos(2 * ph));
      d.tau_meas_Nm = d.tau_cmd_Nm + 0.05f * noise(rng);
      d.power_W = d.tau_meas_Nm * d.hip_vel_rad_s;
      d.alpha = 0.0f;
    }
    s.beta = 0.02f;
    s.loa = 0.6f;
    s.fault = 0;
    const auto k = static_cast<std::size_t>(rate_hz);
    s.heel_strike = (i % k == 0 ? kHeelStrikeLeft : 0) | (i % k == k / 2 ? kHeelStrikeRight : 0);
  }
  return out;
}

}  // namespace exotune::storage::testing
