// The shipped default profile (assets/profiles/default.json) is what the documented
// pipeline produces (app/design/FIT.md):
//   exotune-design fit --seed S --out gait.json
//   exotune-design fit-sts --seed S --params gait.json --out default.json
// This test re-runs it and checks the result against the shipped file.
//
// Tolerance: every fitted parameter within 1 % of its bound range, every power SIM
// within 0.005. With the same compiler and flags the pipeline reproduces bit for bit
// (deterministic per seed); the tolerance is for another compiler or libm, where the
// objective's flat directions (e.g. phi/w pairs with the same half-on velocity) could
// move a little.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exotune/controller/evaluator.hpp>
#include <exotune/design/fit.hpp>
#include <exotune/design/sha256.hpp>
#include <exotune/io/normative_csv.hpp>
#include <exotune/io/param_file.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
namespace ctl = exotune::controller;
namespace design = exotune::design;

namespace {

constexpr double kParamTolShareOfRange = 0.01;
constexpr double kSimTol = 0.005;

const std::string kBin = std::string(EXOTUNE_BINARY_DIR) + "/bin/exotune-design";
const std::string kShipped = std::string(EXOTUNE_SOURCE_DIR) + "/assets/profiles/default.json";

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return nlohmann::json::parse(s.str());
}

int Exec(const std::string& args, const fs::path& log) {
  const int rc = std::system((kBin + " " + args + " >" + log.string() + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace

TEST(DefaultProfile, ShippedFileIsAFitWithProvenance) {
  const auto doc = ReadJson(kShipped);
  const auto& p = doc["provenance"];
  EXPECT_EQ(p["tool"], "exotune-design fit-sts");
  EXPECT_EQ(p["base_provenance"]["tool"], "exotune-design fit");
  EXPECT_EQ(p["base_provenance"]["base_params"], "table defaults");
  EXPECT_EQ(p["seed"], p["base_provenance"]["seed"]);
  // The data it was fitted to are the data in assets/ now (SHA-256 of each file).
  const std::string dir = std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";
  for (const auto& f : p["data"]["files"]) {
    std::ifstream in(dir + "/" + f["file"].get<std::string>(), std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    EXPECT_EQ(design::Sha256Hex(s.str()), f["sha256"]) << f["file"];
  }
  EXPECT_NO_THROW(exotune::io::ReadParamFile(kShipped));
}

TEST(DefaultProfile, RefitReproducesTheShippedSet) {
  const auto shipped_doc = ReadJson(kShipped);
  const auto shipped = exotune::io::ReadParamFile(kShipped).params;
  const std::string seed = std::to_string(shipped_doc["provenance"]["seed"].get<std::uint64_t>());
  const fs::path dir = fs::temp_directory_path() / ("exotune_refit_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string gait = (dir / "gait.json").string();
  const std::string full = (dir / "default.json").string();
  ASSERT_EQ(Exec("fit --seed " + seed + " --out " + gait, dir / "fit.log"), 0);
  ASSERT_EQ(
      Exec("fit-sts --seed " + seed + " --params " + gait + " --out " + full, dir / "fit_sts.log"),
      0);
  const auto refit = exotune::io::ReadParamFile(full).params;
  auto free = design::GaitFreeParams();
  for (const auto& f : design::StsFreeParams()) free.push_back(f);
  for (const auto& f : free) {
    const double tol = kParamTolShareOfRange * (f.max - f.min);
    for (auto id : f.ids) EXPECT_NEAR(refit[id], shipped[id], tol) << ctl::Spec(id).name;
  }
  // Everything not fitted is the table default.
  for (std::size_t i = 0; i < ctl::kParamCount; ++i) {
    bool fitted = false;
    for (const auto& f : free)
      for (auto id : f.ids) fitted |= static_cast<std::size_t>(id) == i;
    if (!fitted) {
      EXPECT_EQ(shipped.values[i], ctl::kParamTable[i].default_value) << ctl::kParamTable[i].name;
    }
  }
  // And the SIM table it ships with is what the refit gives.
  const auto refit_doc = ReadJson(full);
  const auto& a = shipped_doc["provenance"]["result"];
  const auto& b = refit_doc["provenance"]["result"];
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i]["name"], b[i]["name"]);
    EXPECT_NEAR(a[i]["sim_power"].get<double>(), b[i]["sim_power"].get<double>(), kSimTol)
        << a[i]["name"];
  }
  fs::remove_all(dir);
}

TEST(DefaultProfile, MeetsItsMeasuredSimFloors) {
  // Two-sided guards around what the shipped set measured (FIT.md), so a change to the
  // law or the evaluator that moves them shows up here.
  const auto p = exotune::io::ReadParamFile(kShipped).params;
  const auto data =
      exotune::io::ReadNormativeDir(std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative");
  for (const auto& r : ctl::Evaluate(p, data)) {
    if (r.name.find("walk_natural") != std::string::npos) {
      EXPECT_GT(r.sim_power, 0.97);
    } else if (r.name.find("walk") != std::string::npos) {
      EXPECT_GT(r.sim_power, 0.91) << r.name;
    } else if (r.name.find("stair_ascent") != std::string::npos) {
      EXPECT_GT(r.sim_power, 0.94);
    } else if (r.name.find("sit_to_stand") != std::string::npos) {
      EXPECT_GT(r.sim_power, 0.95);
    }
    EXPECT_LE(r.sim_power, 1.0) << r.name;
  }
}

// The designed set has the biological magnitude: at LoA 1 the law delivers the full
// normative hip moment of level walking (the fit's magnitude term, FIT.md). Measured at
// LoA 0.3 and divided by it, so that the 22 N·m clamp (which binds at LoA 1 on fast
// walking and stairs) does not hide the law's own magnitude. The first fitted profile
// gave 28-36 % of the walking moment (6.8 N·m peak extension at LoA 1 for 70 kg, natural
// walking, against 24.6 N·m biological), so the console's auto-ramp to 22 N·m could
// never get there.
TEST(DefaultProfile, DeliversTheBiologicalMomentOfLevelWalkingAtFullAssistance) {
  const auto p = exotune::io::ReadParamFile(kShipped).params;
  const auto data =
      exotune::io::ReadNormativeDir(std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative");
  ctl::EvalOptions o;  // 70 kg, 250 Hz, filters in the loop
  o.loa = 0.3;
  int walking = 0;
  for (const auto& a : data) {
    if (a.kind != ctl::ActivityKind::kGait || a.name.find("walk") == std::string::npos) continue;
    ++walking;
    const auto r = ctl::EvaluateActivity(p, a, o);
    double tt = 0.0, mm = 0.0, peak_m = 0.0;
    for (std::size_t b = 0; b < r.bio_moment_Nm_per_kg.size(); ++b) {
      const double m = r.bio_moment_Nm_per_kg[b];
      if (!std::isfinite(m)) continue;
      const double tau = r.exo_torque_Nm_per_kg[b] / o.loa;
      tt += tau * tau;
      mm += m * m;
      peak_m = std::max(peak_m, -m);
    }
    // RMS within 15 % of the biological moment's, at every walking speed.
    const double rms_ratio = std::sqrt(tt / mm);
    EXPECT_GT(rms_ratio, 0.85) << a.name;
    EXPECT_LT(rms_ratio, 1.15) << a.name;
    if (a.name.find("walk_natural") == std::string::npos) continue;
    // Natural walking, 70 kg: the peak extension torque at LoA 1 is at least 70 % of the
    // biological peak extension moment (0.351 N·m/kg, 24.6 N·m, so at least 17.2 N·m).
    const double floor_Nm = 0.7 * peak_m * o.body_mass_kg;
    EXPECT_GE(r.peak_extension_Nm / o.loa, floor_Nm);
    // And straight at LoA 1, clamp and slew limit in the loop, as the console sees it.
    ctl::EvalOptions full;
    full.loa = 1.0;
    EXPECT_GE(ctl::EvaluateActivity(p, a, full).peak_extension_Nm, floor_Nm);
  }
  EXPECT_EQ(walking, 5);
}
