#include <gtest/gtest.h>

#include <cmath>
#include <exotune/controller/params.hpp>
#include <exotune/io/param_file.hpp>
#include <filesystem>
#include <fstream>
#include <set>

namespace ctl = exotune::controller;
namespace io = exotune::io;

TEST(ParamTable, EveryEntryHasNameUnitDocAndSaneBounds) {
  std::set<std::string_view> names;
  for (const auto& s : ctl::kParamTable) {
    EXPECT_FALSE(s.name.empty());
    EXPECT_FALSE(s.unit.empty()) << s.name;
    EXPECT_FALSE(s.display_unit.empty()) << s.name;
    EXPECT_GT(s.doc.size(), 20u) << s.name << ": a one-line meaning in words";
    EXPECT_LT(s.min, s.max) << s.name;
    EXPECT_GE(s.default_value, s.min) << s.name;
    EXPECT_LE(s.default_value, s.max) << s.name;
    EXPECT_TRUE(names.insert(s.name).second) << "duplicate " << s.name;
  }
}

TEST(ParamTable, TorqueLimitNeverAboveActuatorPeak) {
  EXPECT_LE(ctl::Spec(ctl::ParamId::kOutTorqueLimit).max, 25.0);
  EXPECT_DOUBLE_EQ(ctl::Spec(ctl::ParamId::kOutTorqueLimit).default_value, 22.0);
}

TEST(ParamTable, FindParamByNameRoundTrips) {
  for (std::size_t i = 0; i < ctl::kParamCount; ++i) {
    auto id = ctl::FindParam(ctl::kParamTable[i].name);
    ASSERT_TRUE(id.has_value());
    EXPECT_EQ(static_cast<std::size_t>(*id), i);
  }
  EXPECT_FALSE(ctl::FindParam("gait.k_ext").has_value());
}

TEST(ParamTable, PerSideTwinsPointAtEachOther) {
  EXPECT_EQ(ctl::Twin(ctl::ParamId::kGaitKExtLeft), ctl::ParamId::kGaitKExtRight);
  EXPECT_EQ(ctl::Twin(ctl::ParamId::kGaitKExtRight), ctl::ParamId::kGaitKExtLeft);
  EXPECT_EQ(ctl::Twin(ctl::ParamId::kDescentLambda), ctl::ParamId::kDescentLambda);
}

TEST(ParamTable, SchemaHashIsStableAndPrintedAsHex) {
  EXPECT_EQ(ctl::ComputeSchemaHash(), ctl::kSchemaHash);
  EXPECT_EQ(io::SchemaHashHex().size(), 16u);
}

TEST(ValidateParam, RefusesNonFiniteAndOutOfRange) {
  const auto id = ctl::ParamId::kDescentLambda;
  EXPECT_EQ(ctl::ValidateParam(id, 0.5), ctl::ParamError::kOk);
  EXPECT_EQ(ctl::ValidateParam(id, std::nan("")), ctl::ParamError::kNonFinite);
  EXPECT_EQ(ctl::ValidateParam(id, INFINITY), ctl::ParamError::kNonFinite);
  EXPECT_EQ(ctl::ValidateParam(id, -0.01), ctl::ParamError::kBelowMin);
  EXPECT_EQ(ctl::ValidateParam(id, 1.01), ctl::ParamError::kAboveMax);
}

TEST(ValidateSet, RejectsInvertedThighRange) {
  auto p = ctl::ParamSet::Defaults();
  p[ctl::ParamId::kDescentThighMin] = 0.4;
  p[ctl::ParamId::kDescentThighMax] = 0.3;
  const auto v = ctl::ValidateSet(p);
  EXPECT_EQ(v.error, ctl::ParamError::kInconsistent);
}

TEST(ParamFile, RoundTripsEveryValue) {
  auto p = ctl::ParamSet::Defaults();
  p[ctl::ParamId::kGaitKExtLeft] = 2.5;
  p[ctl::ParamId::kGaitPhiFlex] = -1.25;
  const auto back = io::ParamsFromJson(io::ParamsToJson(p));
  EXPECT_EQ(back.params, p);
  EXPECT_TRUE(back.defaulted.empty());
}

TEST(ParamFile, UnknownNameIsAnErrorNamingIt) {
  auto doc = io::ParamsToJson(ctl::ParamSet::Defaults());
  doc["params"]["gait.k_extt.left"] = 1.0;
  try {
    io::ParamsFromJson(doc);
    FAIL() << "accepted an unknown name";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("gait.k_extt.left"), std::string::npos) << e.what();
  }
}

TEST(ParamFile, OutOfRangeIsAnErrorNamingParameterAndBounds) {
  auto doc = io::ParamsToJson(ctl::ParamSet::Defaults());
  doc["params"]["output.torque_limit"] = 30.0;
  try {
    io::ParamsFromJson(doc);
    FAIL() << "accepted 30 N·m";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("output.torque_limit"), std::string::npos) << m;
    EXPECT_NE(m.find("above maximum"), std::string::npos) << m;
    EXPECT_NE(m.find("25"), std::string::npos) << m;
  }
}

TEST(ParamFile, NonNumberAndWrongSchemaHashAreErrors) {
  auto doc = io::ParamsToJson(ctl::ParamSet::Defaults());
  doc["params"]["descent.lambda"] = "high";
  EXPECT_THROW(io::ParamsFromJson(doc), std::runtime_error);
  doc = io::ParamsToJson(ctl::ParamSet::Defaults());
  doc["schema_hash"] = "0000000000000000";
  EXPECT_THROW(io::ParamsFromJson(doc), std::runtime_error);
  doc.erase("schema_hash");
  EXPECT_THROW(io::ParamsFromJson(doc), std::runtime_error);
  EXPECT_NO_THROW(io::ParamsFromJson(doc, /*require_hash=*/false));
}

TEST(ParamFile, MissingNamesTakeDefaultsAndAreListed) {
  auto doc = io::ParamsToJson(ctl::ParamSet::Defaults());
  doc["params"].erase("descent.lambda");
  const auto back = io::ParamsFromJson(doc);
  ASSERT_EQ(back.defaulted.size(), 1u);
  EXPECT_EQ(back.defaulted[0], "descent.lambda");
}

TEST(ParamFile, AtomicWriteLeavesNoTemporaryAndReadsBack) {
  const auto dir = std::filesystem::temp_directory_path() / "exotune_param_file_test";
  std::filesystem::create_directories(dir);
  const auto path = (dir / "p.json").string();
  io::WriteJsonAtomically(path, io::ParamsToJson(ctl::ParamSet::Defaults()));
  EXPECT_EQ(io::ReadParamFile(path).params, ctl::ParamSet::Defaults());
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  std::ofstream(path) << "{ not json";
  EXPECT_THROW(io::ReadParamFile(path), std::runtime_error);
  std::filesystem::remove_all(dir);
}
