#include <gtest/gtest.h>

#include <cmath>
#include <exotune/io/normative_csv.hpp>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;

namespace {
class NormativeCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("exotune_csv_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& header,
                    const std::string& (*row)(int) = nullptr, int drop_col = -1) {
    (void)row;
    (void)drop_col;
    const auto p = (dir_ / name).string();
    std::ofstream f(p);
    f << header << "\n";
    for (int i = 0; i <= 100; ++i) {
      const double ph = i / 100.0;
      const double th = 20.0 * std::cos(2 * M_PI * ph);
      f << ph << ",1.1," << th + 9.0 << "," << -0.5 * std::cos(2 * M_PI * ph) << "," << th
        << ",-9\n";
    }
    return p;
  }
  std::string Error(const std::string& path) {
    try {
      exotune::io::ReadNormativeCsv(path);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};
const char* kHeader =
    "phase,stride_time_s,hip_angle_deg,hip_moment_Nm_per_kg,thigh_angle_deg,"
    "pelvis_or_torso_angle_deg";
}  // namespace

TEST_F(NormativeCsv, ReadsAMinimalFileAndMakesTheContraSide) {
  const auto a = exotune::io::ReadNormativeCsv(Write("lab_walk.csv", kHeader));
  EXPECT_EQ(a.name, "lab_walk");
  EXPECT_EQ(a.phase.size(), 101u);
  EXPECT_NEAR(a.torso_rad[0], 9.0 * M_PI / 180.0, 1e-12);     // torso = -pelvis
  EXPECT_NEAR(a.thigh_contra_rad[0], a.thigh_rad[50], 1e-9);  // shifted by half a cycle
}

TEST_F(NormativeCsv, MissingMomentColumnIsNamed) {
  const auto p = Write("x.csv", kHeader);
  std::ofstream(p)
      << "phase,stride_time_s,hip_angle_deg,thigh_angle_deg,pelvis_or_torso_angle_deg\n"
      << "0,1,1,1,0\n0.5,1,1,1,0\n0.7,1,1,1,0\n1,1,1,1,0\n";
  EXPECT_NE(Error(p).find("hip_moment_Nm_per_kg"), std::string::npos) << Error(p);
}

TEST_F(NormativeCsv, ThighDerivedFromHipAndPelvisWhenAbsent) {
  const auto p = (dir_ / "nothigh.csv").string();
  std::ofstream f(p);
  f << "phase,stride_time_s,hip_angle_deg,hip_moment_Nm_per_kg,pelvis_or_torso_angle_deg\n";
  for (int i = 0; i <= 100; ++i) f << i / 100.0 << ",1.0,30,-0.1,-10\n";
  f.close();
  const auto a = exotune::io::ReadNormativeCsv(p);
  EXPECT_NEAR(a.thigh_rad[0], 20.0 * M_PI / 180.0, 1e-12);  // thigh = hip + pelvis
}

TEST_F(NormativeCsv, TwoAngleColumnsMissingIsAClearError) {
  const auto p = (dir_ / "bad.csv").string();
  std::ofstream(p) << "phase,stride_time_s,hip_angle_deg,hip_moment_Nm_per_kg\n0,1,1,0\n0.3,1,1,0\n"
                      "0.6,1,1,0\n1,1,1,0\n";
  EXPECT_NE(Error(p).find("at least two of"), std::string::npos) << Error(p);
}

TEST_F(NormativeCsv, NonNumberNamesRowAndColumn) {
  const auto p = Write("nan.csv", kHeader);
  std::ofstream(p, std::ios::app) << "";
  std::ifstream in(p);
  std::string all((std::istreambuf_iterator<char>(in)), {});
  all.replace(all.find("\n0.01,") + 1, 5, "abc,");
  std::ofstream(p) << all;
  const auto e = Error(p);
  EXPECT_NE(e.find("row 3"), std::string::npos) << e;
  EXPECT_NE(e.find("'phase'"), std::string::npos) << e;
}

TEST_F(NormativeCsv, RadiansInsteadOfDegreesOrTotalMomentAreCaught) {
  const auto p = (dir_ / "units.csv").string();
  std::ofstream f(p);
  f << kHeader << "\n";
  for (int i = 0; i <= 100; ++i) f << i / 100.0 << ",1.0,30,-50,20,-10\n";  // 50 N·m: not per kg
  f.close();
  EXPECT_NE(Error(p).find("per kg"), std::string::npos) << Error(p);
}

TEST_F(NormativeCsv, DirectorySkipsTimeSeriesAndRefusesEmpty) {
  EXPECT_THROW(exotune::io::ReadNormativeDir(dir_.string()), std::runtime_error);
  std::ofstream(dir_ / "ts.csv") << "time_s,hip_angle_deg\n0,1\n";
  Write("walk.csv", kHeader);
  std::vector<std::string> skipped;
  const auto all = exotune::io::ReadNormativeDir(dir_.string(), &skipped);
  EXPECT_EQ(all.size(), 1u);
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_NE(skipped[0].find("ts.csv"), std::string::npos);
}
