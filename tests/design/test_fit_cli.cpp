// exotune-design fit / fit-sts / crossval on bad input: each case exits non-zero with a
// message naming the cause and leaves no output file (nor a temporary one) behind.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kBin = std::string(EXOTUNE_BINARY_DIR) + "/bin/exotune-design";
const std::string kData = std::string(EXOTUNE_SOURCE_DIR) + "/assets/normative";
const std::string kWalk = kData + "/bovi2011/bovi2011_adult_walk_natural.csv";
// Small budgets keep the cases that reach the optimiser quick.
const std::string kQuick = " --starts 1 --evals-per-start 30";

struct Outcome {
  int status = -1;
  std::string out, err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class FitCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("exotune_fit_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "data");
    fs::create_directories(dir_ / "out");
  }
  void TearDown() override { fs::remove_all(dir_); }

  Outcome Exec(const std::string& args) const {
    const std::string cmd =
        kBin + " " + args + " >" + (dir_ / "stdout").string() + " 2>" + (dir_ / "stderr").string();
    const int rc = std::system(cmd.c_str());
    Outcome r;
    r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    r.out = Slurp(dir_ / "stdout");
    r.err = Slurp(dir_ / "stderr");
    return r;
  }
  std::string Out() const { return (dir_ / "out" / "fit.json").string(); }
  std::string Data() const { return (dir_ / "data").string(); }
  // Nothing at all was written into out/ (no result, no FILE.tmp.<pid>).
  bool OutputFolderEmpty() const { return fs::is_empty(dir_ / "out"); }

  // The natural-walking file with one transformation applied line by line.
  void WriteWalkCopy(const std::string& name,
                     const std::function<std::string(int, const std::string&)>& edit) const {
    std::ifstream in(kWalk);
    std::ofstream out(dir_ / "data" / name);
    std::string line;
    for (int row = 0; std::getline(in, line); ++row) out << edit(row, line) << "\n";
  }
  void WriteFile(const std::string& rel, const std::string& text) const {
    std::ofstream(dir_ / rel) << text;
  }
  fs::path dir_;
};

// Replace cell `col` (0-based) of a CSV line.
std::string SetCell(const std::string& line, int col, const std::string& value) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  cells[static_cast<std::size_t>(col)] = value;
  std::string out;
  for (std::size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + cells[i];
  return out;
}

void ExpectFailure(const Outcome& r, const std::string& cause) {
  EXPECT_NE(r.status, 0) << r.err;
  EXPECT_NE(r.err.find(cause), std::string::npos) << "stderr: " << r.err;
}

}  // namespace

TEST_F(FitCli, MissingDataFolderFails) {
  const Outcome r = Exec("fit --data " + Data() + "/nowhere --out " + Out());
  ExpectFailure(r, "is not a directory");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, EmptyDataFolderFails) {
  const Outcome r = Exec("fit --data " + Data() + " --out " + Out());
  ExpectFailure(r, "holds no normative activity CSV");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, MalformedCsvRowFails) {
  WriteWalkCopy("walk.csv", [](int row, const std::string& l) { return row == 5 ? l + ",1" : l; });
  const Outcome r = Exec("fit --data " + Data() + " --out " + Out());
  ExpectFailure(r, "row 6");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, MissingMomentColumnFails) {
  // hip_moment_Nm_per_kg is column 3; rename it.
  WriteWalkCopy("walk.csv", [](int row, const std::string& l) {
    return row == 0 ? SetCell(l, 3, "hip_moment_Nm") : l;
  });
  const Outcome r = Exec("fit --data " + Data() + " --out " + Out());
  ExpectFailure(r, "missing required column 'hip_moment_Nm_per_kg'");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, AnglesInRadiansFail) {
  // Columns 2, 4, 5 are hip, thigh, pelvis angle in degrees: write them in radians.
  WriteWalkCopy("walk.csv", [](int row, const std::string& l) {
    if (row == 0) return l;
    std::string out = l;
    for (int c : {2, 4, 5}) {
      std::stringstream ss(out);
      std::string cell;
      for (int i = 0; i <= c; ++i) std::getline(ss, cell, ',');
      out = SetCell(out, c, std::to_string(std::stod(cell) * 3.14159265 / 180.0));
    }
    return out;
  });
  const Outcome r = Exec("fit --data " + Data() + " --out " + Out());
  ExpectFailure(r, "angles must be in degrees");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, MomentInNewtonMetresInsteadOfPerKilogramFails) {
  WriteWalkCopy("walk.csv", [](int row, const std::string& l) {
    if (row == 0) return l;
    std::stringstream ss(l);
    std::string cell;
    for (int i = 0; i <= 3; ++i) std::getline(ss, cell, ',');
    return SetCell(l, 3, std::to_string(std::stod(cell) * 70.0));
  });
  const Outcome r = Exec("fit --data " + Data() + " --out " + Out());
  ExpectFailure(r, "moments must be per kg");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, NanInTheDataFails) {
  WriteWalkCopy("walk.csv",
                [](int row, const std::string& l) { return row == 20 ? SetCell(l, 4, "NaN") : l; });
  const Outcome r = Exec("fit --data " + Data() + " --out " + Out());
  ExpectFailure(r, "column 'thigh_angle_deg': empty or not finite");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, NanInAGaitMomentFails) {
  WriteWalkCopy("walk.csv",
                [](int row, const std::string& l) { return row == 20 ? SetCell(l, 3, "nan") : l; });
  const Outcome r = Exec("fit --data " + Data() + " --out " + Out());
  ExpectFailure(r, "hip_moment_Nm_per_kg");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, BoundsThatExcludeTheStartPointFail) {
  WriteFile("bounds.json", R"({"gait.w_ext": [0, 5]})");
  const Outcome r = Exec("fit --bounds " + (dir_ / "bounds.json").string() + " --out " + Out());
  ExpectFailure(r, "the start point gait.w_ext = -3");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, BoundsBeyondTheTableFail) {
  WriteFile("bounds.json", R"({"gait.k_ext": [0, 50]})");
  const Outcome r = Exec("fit --bounds " + (dir_ / "bounds.json").string() + " --out " + Out());
  ExpectFailure(r, "reach outside the parameter table's");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, NonConvergenceFailsWithoutOutput) {
  const Outcome r = Exec("fit" + kQuick + " --max-evals 3 --out " + Out());
  ExpectFailure(r, "did not converge");
  EXPECT_EQ(r.status, 1);
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, UnknownActivityInTheWeightsFails) {
  WriteFile("w.json", R"({"bovi2011_adult_ramp_ascent": 1})");
  const Outcome r = Exec("fit --weights " + (dir_ / "w.json").string() + " --out " + Out());
  ExpectFailure(r, "no activity 'bovi2011_adult_ramp_ascent'");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, MalformedWeightsFileFails) {
  WriteFile("w.json", R"({"bovi2011_adult_walk_natural": )");
  const Outcome r = Exec("fit --weights " + (dir_ / "w.json").string() + " --out " + Out());
  ExpectFailure(r, "is not valid JSON");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, NegativeWeightFails) {
  WriteFile("w.json", R"({"bovi2011_adult_walk_natural": -1})");
  const Outcome r = Exec("fit --weights " + (dir_ / "w.json").string() + " --out " + Out());
  ExpectFailure(r, "weights are finite and >= 0");
  EXPECT_TRUE(OutputFolderEmpty());
}

TEST_F(FitCli, OutputIntoAMissingFolderFailsBeforeFitting) {
  const Outcome r = Exec("fit --out " + (dir_ / "nowhere" / "fit.json").string());
  ExpectFailure(r, "does not exist");
}

TEST_F(FitCli, FitSucceedsAndWritesJsonSummaryAndProvenance) {
  // One activity (a copy of natural walking) keeps this quick.
  fs::copy_file(kWalk, dir_ / "data" / "bovi2011_adult_walk_natural.csv");
  const Outcome r = Exec("fit --json --seed 3" + kQuick + " --data " + Data() + " --out " + Out());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["activities"].size(), 1u);
  EXPECT_EQ(j["activities"][0]["name"], "bovi2011_adult_walk_natural");
  EXPECT_TRUE(j["activities"][0]["sim_power"].is_number());
  EXPECT_TRUE(j["activities"][0]["sim_torque"].is_number());
  EXPECT_TRUE(j["objective"].is_number());
  EXPECT_TRUE(j["wall_s"].is_number());
  const auto doc = nlohmann::json::parse(Slurp(Out()));
  const auto& p = doc["provenance"];
  EXPECT_EQ(p["seed"], 3);
  EXPECT_EQ(p["software_version"], EXOTUNE_VERSION_FOR_TEST);
  EXPECT_EQ(p["data"]["files"][0]["sha256"].get<std::string>().size(), 64u);
  EXPECT_TRUE(p["optimizer"]["name"].get<std::string>().find("NLopt") == 0);
  EXPECT_TRUE(p["objective"]["value"]["total"].is_number());
  EXPECT_TRUE(p["wall_s"].is_number());
  EXPECT_TRUE(doc.contains("schema_hash"));
  // Only the result: no temporary file left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_ / "out")) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

// --free adds parameters to the fitted set: a group by its prefix (here output, which
// leaves out output.loa_rate_max, without effect in the evaluator), a single parameter,
// and a per-side pair by its name without .left/.right, tied. Provenance lists them.
TEST_F(FitCli, FreeAddsGroupsAndParametersToTheFittedSet) {
  fs::copy_file(kWalk, dir_ / "data" / "bovi2011_adult_walk_natural.csv");
  const Outcome r = Exec("fit --json --free output,blend.w_sc,sts.k" + kQuick + " --data " +
                         Data() + " --out " + Out());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto doc = nlohmann::json::parse(Slurp(Out()));
  const auto& p = doc["provenance"];
  std::vector<std::string> fitted;
  for (const auto& f : p["fitted"]) fitted.push_back(f["name"].get<std::string>());
  const std::vector<std::string> expected = {"gait.k_ext",          "gait.theta_ext_eq",
                                             "gait.k_flex",         "gait.theta_flex_eq",
                                             "gait.w_ext",          "gait.phi_ext",
                                             "gait.w_flex",         "gait.phi_flex",
                                             "output.vel_cutoff",   "output.torque_cutoff",
                                             "output.torque_limit", "output.slew_limit",
                                             "blend.w_sc",          "sts.k"};
  EXPECT_EQ(fitted, expected);
  EXPECT_EQ(p["free_option"], "output,blend.w_sc,sts.k");
  // The tied pair gets one value on both sides; the fitted value is in the file.
  const auto& params = doc["params"];
  EXPECT_EQ(params["sts.k.left"], params["sts.k.right"]);
  EXPECT_EQ(params["output.torque_cutoff"], p["fitted"][9]["value"]);
}

TEST_F(FitCli, FreeWithAnUnknownNameFails) {
  const Outcome r = Exec("fit --free blend,nonsense --out " + Out());
  ExpectFailure(r, "--free: 'nonsense' is neither a parameter nor a group");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(OutputFolderEmpty());
}

// evaluate --json --curves: the phase-averaged curves the SIMs are computed over, so a
// SIM over part of the cycle can be computed outside (FIT.md, the stair-ascent seam).
TEST_F(FitCli, EvaluateCurvesGiveTheSimOverTheirBins) {
  fs::copy_file(kWalk, dir_ / "data" / "bovi2011_adult_walk_natural.csv");
  const Outcome r = Exec("evaluate --json --curves --data " + Data());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["activities"].size(), 1u);
  const auto& a = j["activities"][0];
  const auto& c = a["curves"];
  ASSERT_EQ(c["phase"].size(), 101u);
  double dot = 0.0, ee = 0.0, bb = 0.0;
  for (std::size_t i = 0; i < c["phase"].size(); ++i) {
    const double e = c["exo_power_W_per_kg"][i].get<double>();
    const double b = c["bio_power_W_per_kg"][i].get<double>();
    dot += e * b;
    ee += e * e;
    bb += b * b;
  }
  EXPECT_NEAR(dot / std::sqrt(ee * bb), a["sim_power"].get<double>(), 1e-9);
  EXPECT_EQ(c["exo_torque_Nm_per_kg"].size(), 101u);
  EXPECT_EQ(c["bio_moment_Nm_per_kg"].size(), 101u);
  // Without --curves the JSON stays as it was.
  const Outcome plain = Exec("evaluate --json --data " + Data());
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_FALSE(nlohmann::json::parse(plain.out)["activities"][0].contains("curves"));
}

TEST_F(FitCli, CrossvalReportsTheLeftOutActivity) {
  fs::copy_file(kWalk, dir_ / "data" / "bovi2011_adult_walk_natural.csv");
  fs::copy_file(kData + "/bovi2011/bovi2011_adult_walk_speedM.csv",
                dir_ / "data" / "bovi2011_adult_walk_speedM.csv");
  const Outcome r = Exec("crossval --json" + kQuick + " --data " + Data());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["folds"].size(), 2u);
  EXPECT_EQ(j["folds"][0]["left_out"], "bovi2011_adult_walk_natural");
  EXPECT_GT(j["folds"][0]["sim_power"].get<double>(), 0.5);
}

namespace {

// Synthetic data (by name or by a `synthetic` column) is never a reference: the table
// lists it apart with no SIM, the JSON gives it null SIMs, and a fit leaves it out.
TEST_F(FitCli, SyntheticActivitiesGetNoSimInTablesOrJson) {
  WriteWalkCopy("walk_measured.csv", [](int, const std::string& l) { return l; });
  WriteWalkCopy("synthetic_ramp_5deg.csv", [](int, const std::string& l) { return l; });
  WriteWalkCopy("ramp_by_column.csv",
                [](int row, const std::string& l) { return l + (row == 0 ? ",synthetic" : ",1"); });
  const auto json = Exec("evaluate --data " + Data() + " --json");
  ASSERT_EQ(json.status, 0) << json.err;
  const auto j = nlohmann::json::parse(json.out);
  int synthetic = 0;
  for (const auto& a : j["activities"]) {
    const bool is_synthetic = a["name"] != "walk_measured";
    EXPECT_EQ(a["synthetic"].get<bool>(), is_synthetic) << a["name"];
    if (is_synthetic) {
      ++synthetic;
      EXPECT_TRUE(a["sim_power"].is_null()) << a["name"];
      EXPECT_TRUE(a["sim_torque"].is_null()) << a["name"];
      EXPECT_TRUE(a["bio_positive_work_reduction_pct"].is_null()) << a["name"];
      EXPECT_TRUE(a["exo_positive_work_J_per_kg"].is_number()) << a["name"];
    } else {
      EXPECT_GT(a["sim_power"].get<double>(), 0.5);
    }
  }
  EXPECT_EQ(synthetic, 2);
  // The table: the measured walk under "Hip-intensive", the two synthetic ones under
  // their own heading, each with "-" for both SIMs.
  const auto table = Exec("evaluate --data " + Data());
  ASSERT_EQ(table.status, 0) << table.err;
  const auto hip = table.out.find("Hip-intensive activities");
  const auto syn = table.out.find("Synthetic (not measured");
  ASSERT_NE(hip, std::string::npos) << table.out;
  ASSERT_NE(syn, std::string::npos) << table.out;
  EXPECT_LT(table.out.find("walk_measured"), syn);
  for (const char* name : {"synthetic_ramp_5deg (synthetic)", "ramp_by_column (synthetic)"}) {
    const auto at = table.out.find(name);
    ASSERT_NE(at, std::string::npos) << name << "\n" << table.out;
    EXPECT_GT(at, syn) << name;
    std::istringstream row(table.out.substr(at + std::string(name).size()));
    std::string sim_power, sim_torque;
    row >> sim_power >> sim_torque;
    EXPECT_EQ(sim_power, "-") << name;
    EXPECT_EQ(sim_torque, "-") << name;
  }
}

TEST_F(FitCli, ASyntheticColumnThatIsNotZeroOrOneEverywhereIsRefused) {
  WriteWalkCopy("mixed.csv", [](int row, const std::string& l) {
    return l + (row == 0 ? ",synthetic" : (row == 7 ? ",0" : ",1"));
  });
  const auto r = Exec("evaluate --data " + Data());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("row 8, column 'synthetic'"), std::string::npos) << r.err;
}

}  // namespace
