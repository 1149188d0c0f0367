#include "report.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace exotune::design_cli {
namespace ctl = exotune::controller;
namespace fs = std::filesystem;

std::string AssetsDir() {
  if (const char* env = std::getenv("EXOTUNE_ASSETS"); env && *env) return env;
  return std::string(EXOTUNE_SOURCE_DIR) + "/assets";
}
std::string DefaultDataDir() { return AssetsDir() + "/normative"; }
std::string DefaultProfilePath() { return AssetsDir() + "/profiles/default.json"; }

ParamsChoice LoadParamsOrDefault(const std::string& path) {
  if (!path.empty()) return {io::ReadParamFile(path).params, path};
  const std::string def = DefaultProfilePath();
  if (fs::exists(def)) return {io::ReadParamFile(def).params, def};
  return {ctl::ParamSet::Defaults(), "table defaults"};
}

std::string PaperSimPowerText(const std::string& name) {
  auto has = [&](const char* s) { return name.find(s) != std::string::npos; };
  if (has("walk")) return "0.975-0.981";
  if (has("stair_ascent")) return "0.966-0.967";
  if (has("sit_to_stand")) return "0.91 (in vivo)";
  return "-";
}

namespace {
std::string Num(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}
std::string Short(const std::string& name) {
  std::string s = name;
  for (const char* pre : {"bovi2011_adult_", "opencap_"}) {
    if (s.rfind(pre, 0) == 0) s = s.substr(std::string(pre).size());
  }
  return s;
}
}  // namespace

void PrintTableI(const std::vector<ctl::ActivityResult>& results, bool with_paper) {
  struct Section {
    const char* title;
    bool (*in)(const ctl::ActivityResult&);
  };
  const Section sections[] = {
      {"Hip-intensive activities",
       [](const ctl::ActivityResult& r) {
         return !r.synthetic && r.kind == ctl::ActivityKind::kGait;
       }},
      {"Descent (extension attenuated by design)",
       [](const ctl::ActivityResult& r) {
         return !r.synthetic && r.kind == ctl::ActivityKind::kDescent;
       }},
      {"Sit-to-stand / stand-to-sit (SIM against an estimated moment)",
       [](const ctl::ActivityResult& r) {
         return !r.synthetic && (r.kind == ctl::ActivityKind::kSitToStand ||
                                 r.kind == ctl::ActivityKind::kStandToSit);
       }},
      // Synthetic data is not a reference: no SIM is reported against it, only what the
      // law does on it.
      {"Synthetic (not measured: no SIM against it)",
       [](const ctl::ActivityResult& r) { return r.synthetic; }},
  };
  for (const auto& sec : sections) {
    bool any = false;
    for (const auto& r : results) any |= sec.in(r);
    if (!any) continue;
    std::printf("\n%s\n", sec.title);
    std::printf("%-22s %9s %10s %s%12s %12s %10s %9s %8s\n", "activity", "SIM power", "SIM torque",
                with_paper ? "    paper SIM  " : "", "exo W+ J/kg", "bio W+ red.%", "peak ext N·m",
                "HS rate", "HS ms");
    for (const auto& r : results) {
      if (!sec.in(r)) continue;
      std::string name = Short(r.name) + (r.synthetic ? " (synthetic)" : "");
      const double sim_power = r.synthetic ? std::nan("") : r.sim_power;
      const double sim_torque = r.synthetic ? std::nan("") : r.sim_torque;
      std::printf(
          "%-22s %9s %10s %s%12s %12s %10s %9s %8s\n", name.c_str(), Num(sim_power, 3).c_str(),
          Num(sim_torque, 3).c_str(),
          with_paper
              ? ("  " +
                 std::string(
                     13 - std::min<std::size_t>(
                              13, PaperSimPowerText(r.synthetic ? std::string() : r.name).size()),
                     ' ') +
                 PaperSimPowerText(r.synthetic ? std::string() : r.name))
                    .c_str()
              : "",
          Num(r.exo_positive_work_J_per_kg, 3).c_str(),
          Num(r.synthetic ? std::nan("") : r.bio_positive_work_reduction_pct, 1).c_str(),
          Num(r.peak_extension_Nm, 1).c_str(), Num(r.hs_detection_rate, 2).c_str(),
          Num(r.hs_timing_error_ms, 1).c_str());
    }
  }
}

nlohmann::json ResultsJson(const std::vector<ctl::ActivityResult>& results, bool with_curves) {
  auto num = [](double v) -> nlohmann::json {
    if (!std::isfinite(v)) return nullptr;
    return v;
  };
  nlohmann::json j;
  j["activities"] = nlohmann::json::array();
  for (const auto& r : results) {
    j["activities"].push_back({{"name", r.name},
                               {"kind", std::string(ctl::ToString(r.kind))},
                               {"synthetic", r.synthetic},
                               // null for synthetic data: it is no reference to be similar to.
                               {"sim_power", r.synthetic ? nullptr : num(r.sim_power)},
                               {"sim_torque", r.synthetic ? nullptr : num(r.sim_torque)},
                               {"bio_positive_work_reduction_pct",
                                r.synthetic ? nullptr : num(r.bio_positive_work_reduction_pct)},
                               {"exo_positive_work_J_per_kg", num(r.exo_positive_work_J_per_kg)},
                               {"exo_negative_work_J_per_kg", num(r.exo_negative_work_J_per_kg)},
                               {"peak_extension_Nm", num(r.peak_extension_Nm)},
                               {"peak_flexion_Nm", num(r.peak_flexion_Nm)},
                               {"hs_detection_rate", num(r.hs_detection_rate)},
                               {"hs_timing_error_ms", num(r.hs_timing_error_ms)},
                               {"hs_true", r.hs_true},
                               {"hs_detected", r.hs_detected},
                               {"hs_false", r.hs_false}});
    if (with_curves) {
      auto arr = [&](const std::vector<double>& v) {
        nlohmann::json a = nlohmann::json::array();
        for (double x : v) a.push_back(num(x));
        return a;
      };
      j["activities"].back()["curves"] = {{"phase", arr(r.phase)},
                                          {"exo_torque_Nm_per_kg", arr(r.exo_torque_Nm_per_kg)},
                                          {"exo_power_W_per_kg", arr(r.exo_power_W_per_kg)},
                                          {"bio_moment_Nm_per_kg", arr(r.bio_moment_Nm_per_kg)},
                                          {"bio_power_W_per_kg", arr(r.bio_power_W_per_kg)}};
    }
  }
  return j;
}

}  // namespace exotune::design_cli
