#include "fit_common.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exotune/design/sha256.hpp>
#include <exotune/io/normative_csv.hpp>
#include <exotune/io/param_file.hpp>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "report.hpp"

namespace exotune::design_cli {
namespace ctl = exotune::controller;
namespace fs = std::filesystem;
using design::FitInputError;

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FitInputError("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json ReadJsonFile(const std::string& path, const char* what) {
  const std::string text = ReadAll(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw FitInputError(std::string(what) + " '" + path + "' is not valid JSON: " + e.what());
  }
}

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

const char* TargetName(FitTarget t) { return t == FitTarget::kGait ? "gait" : "sts"; }

}  // namespace

LoadedData LoadData(const std::string& dir) {
  LoadedData d;
  d.dir = dir;
  try {
    d.activities = io::ReadNormativeDir(dir, &d.skipped);
  } catch (const std::exception& e) {
    throw FitInputError(std::string("normative data: ") + e.what());
  }
  std::set<std::string> names;
  for (const auto& a : d.activities) {
    if (!names.insert(a.name).second)
      throw FitInputError("normative data: two files are named '" + a.name +
                          "' (activities are named by file stem; weights need unique names)");
    double lo = 1e9, hi = -1e9, mmax = 0.0;
    for (double h : a.hip_rad) {
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
    for (double m : a.moment_Nm_per_kg) {
      if (std::isfinite(m)) mmax = std::max(mmax, std::abs(m));
    }
    if ((hi - lo) * kRadToDeg < 2.0)
      throw FitInputError("'" + a.source + "': the hip angle moves only " +
                          Num((hi - lo) * kRadToDeg) +
                          " deg over the movement; angles must be in degrees (radians?)");
    if (mmax < 1e-3)
      throw FitInputError("'" + a.source + "': hip_moment_Nm_per_kg is zero everywhere");
    DataFile f;
    f.path = a.source;
    const std::string bytes = ReadAll(a.source);
    f.bytes = bytes.size();
    f.sha256 = design::Sha256Hex(bytes);
    d.files.push_back(std::move(f));
  }
  return d;
}

double DefaultWeight(const ctl::NormativeActivity& a, FitTarget target) {
  if (a.synthetic) return 0.0;
  if (target == FitTarget::kSts) {
    // Sit-to-stand, plus the gait activities at a tenth of their gait weight so that the
    // sit-to-stand spring (active wherever the blend is) cannot spoil walking and stairs.
    if (a.kind == ctl::ActivityKind::kSitToStand) return 1.0;
    if (a.kind == ctl::ActivityKind::kStandToSit) return 0.0;
    return 0.1 * DefaultWeight(a, FitTarget::kGait);
  }
  switch (a.kind) {
    case ctl::ActivityKind::kGait:
      return a.name.find("stair") != std::string::npos ? 5.0 : 1.0;
    case ctl::ActivityKind::kDescent:
      return 0.25;
    case ctl::ActivityKind::kSitToStand:
    case ctl::ActivityKind::kStandToSit:
      return 0.0;
  }
  return 0.0;
}

std::vector<double> Weights(const LoadedData& data, FitTarget target,
                            const std::string& weights_file) {
  std::vector<double> w;
  for (const auto& a : data.activities) w.push_back(DefaultWeight(a, target));
  if (weights_file.empty()) return w;
  const auto doc = ReadJsonFile(weights_file, "weights file");
  if (!doc.is_object())
    throw FitInputError("weights file '" + weights_file +
                        "': expected an object {\"activity\": weight, ...}");
  for (const auto& [name, value] : doc.items()) {
    std::size_t k = data.activities.size();
    for (std::size_t i = 0; i < data.activities.size(); ++i) {
      if (data.activities[i].name == name) k = i;
    }
    if (k == data.activities.size()) {
      std::string known;
      for (const auto& a : data.activities) known += (known.empty() ? "" : ", ") + a.name;
      throw FitInputError("weights file '" + weights_file + "': no activity '" + name +
                          "' in the data (activities: " + known + ")");
    }
    if (!value.is_number())
      throw FitInputError("weights file '" + weights_file + "': weight of '" + name +
                          "' is not a number: " + value.dump());
    const double v = value.get<double>();
    if (!std::isfinite(v) || v < 0.0)
      throw FitInputError("weights file '" + weights_file + "': weight of '" + name + "' is " +
                          Num(v) + "; weights are finite and >= 0");
    if (v > 0.0 && data.activities[k].synthetic)
      throw FitInputError("weights file '" + weights_file + "': '" + name +
                          "' is synthetic; synthetic activities are never fitted");
    w[k] = v;
  }
  return w;
}

void ApplyBoundsFile(std::vector<design::FreeParam>* free, const std::string& bounds_file) {
  if (bounds_file.empty()) return;
  const auto doc = ReadJsonFile(bounds_file, "bounds file");
  if (!doc.is_object())
    throw FitInputError("bounds file '" + bounds_file +
                        "': expected an object {\"name\": [min, max], ...}");
  for (const auto& [name, value] : doc.items()) {
    design::FreeParam* f = nullptr;
    for (auto& p : *free) {
      if (p.name == name) f = &p;
    }
    if (!f) {
      std::string known;
      for (const auto& p : *free) known += (known.empty() ? "" : ", ") + p.name;
      throw FitInputError("bounds file '" + bounds_file + "': '" + name +
                          "' is not a fitted parameter (fitted: " + known + ")");
    }
    if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number())
      throw FitInputError("bounds file '" + bounds_file + "': '" + name +
                          "' must be [min, max] in SI units, got " + value.dump());
    f->min = value[0].get<double>();
    f->max = value[1].get<double>();
  }
}

void AddFreeParams(std::vector<design::FreeParam>* free, const std::string& list) {
  if (list.empty()) return;
  auto add = [free](ctl::ParamId id) {
    const auto& s = ctl::Spec(id);
    if (s.side == ctl::ParamSide::kRight) return;  // tied to its left twin
    std::string name(s.name);
    if (s.side == ctl::ParamSide::kLeft) name = name.substr(0, name.rfind('.'));
    for (const auto& f : *free) {
      if (f.name == name) return;  // already fitted
    }
    design::FreeParam f{name, {id}, s.min, s.max};
    if (s.side == ctl::ParamSide::kLeft) f.ids.push_back(ctl::Twin(id));
    free->push_back(std::move(f));
  };
  std::stringstream ss(list);
  std::string token;
  while (std::getline(ss, token, ',')) {
    if (token.empty()) continue;
    if (const auto id = ctl::FindParam(token)) {
      add(*id);
      continue;
    }
    if (const auto left = ctl::FindParam(token + ".left")) {
      add(*left);
      continue;
    }
    bool group = false;
    if (token != "safety") {
      for (std::size_t i = 0; i < ctl::kParamCount; ++i) {
        const auto id = static_cast<ctl::ParamId>(i);
        const std::string_view name = ctl::Spec(id).name;
        if (name.substr(0, name.find('.')) != token) continue;
        group = true;
        if (id != ctl::ParamId::kOutLoaRateMax) add(id);
      }
    }
    if (!group)
      throw FitInputError("--free: '" + token +
                          "' is neither a parameter nor a group (groups: gait, sts, descent, "
                          "blend, reset, hs, output; see exotune-design params)");
  }
}

std::vector<bool> MagnitudeReference(const LoadedData& data, FitTarget target) {
  std::vector<bool> ref;
  for (const auto& a : data.activities) {
    // fit-sts has none: its torque term alone sets the sit-to-stand spring's magnitude
    // (RMS 0.98 of the estimated moment), and anchoring it with the 22 N·m clamp binding
    // at the fit's LoA drove sts.k to 2.7 N·m/kg/rad to make up for the clamp.
    ref.push_back(!a.synthetic && target == FitTarget::kGait && IsLevelWalking(a));
  }
  return ref;
}

bool IsLevelWalking(const ctl::NormativeActivity& a) {
  return a.kind == ctl::ActivityKind::kGait && a.name.find("walk") != std::string::npos;
}

ctl::EvalOptions FitEvalOptions() {
  ctl::EvalOptions o;
  o.strides = 4;
  o.warmup_strides = 1;
  return o;
}

ctl::EvalOptions ReportEvalOptions() { return ctl::EvalOptions{}; }

FitRun PrepareFit(const FitSetup& s) {
  FitRun run;
  run.data = LoadData(s.data_dir);
  run.weights = Weights(run.data, s.target, s.weights_file);
  try {
    // fit designs afresh from the table; fit-sts refines a set (default: the shipped one).
    const bool table =
        s.params_file == "table" || (s.params_file.empty() && s.target == FitTarget::kGait);
    const ParamsChoice pc = table ? ParamsChoice{ctl::ParamSet::Defaults(), "table defaults"}
                                  : LoadParamsOrDefault(s.params_file);
    run.params_source = pc.source;
    run.problem.base = pc.params;
    if (pc.source != "table defaults") {
      run.base_provenance = io::ReadParamFile(pc.source).provenance;
    }
  } catch (const std::exception& e) {
    throw FitInputError(std::string("base parameters (--params): ") + e.what());
  }
  run.problem.free =
      s.target == FitTarget::kGait ? design::GaitFreeParams() : design::StsFreeParams();
  AddFreeParams(&run.problem.free, s.free_list);
  ApplyBoundsFile(&run.problem.free, s.bounds_file);
  ctl::ParamSet start_set = ctl::ParamSet::Defaults();
  run.start_source = "table defaults";
  if (!s.start_file.empty()) {
    try {
      start_set = io::ReadParamFile(s.start_file).params;
    } catch (const std::exception& e) {
      throw FitInputError(std::string("start point (--start): ") + e.what());
    }
    run.start_source = s.start_file;
  }
  run.problem.start = design::ValuesOf(run.problem.free, start_set);
  run.problem.activities = run.data.activities;
  run.problem.weights = run.weights;
  run.problem.magnitude_reference = MagnitudeReference(run.data, s.target);
  run.problem.terms = s.terms;
  run.problem.eval = FitEvalOptions();
  design::CheckProblem(run.problem);
  return run;
}

void RunPreparedFit(FitRun* run, const design::OptimizerSettings& settings) {
  const auto t0 = std::chrono::steady_clock::now();
  run->fit = design::Fit(run->problem, settings);
  run->results = ctl::Evaluate(run->fit.params, run->data.activities, ReportEvalOptions());
  run->wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {
nlohmann::json MagnitudeReferenceNames(const FitRun& run) {
  nlohmann::json names = nlohmann::json::array();
  const auto& ref = run.problem.magnitude_reference;
  for (std::size_t i = 0; i < run.data.activities.size() && i < ref.size(); ++i) {
    if (ref[i] && run.weights[i] > 0.0) names.push_back(run.data.activities[i].name);
  }
  return names;
}
}  // namespace

nlohmann::json Provenance(const FitRun& run, const FitSetup& s, const std::string& tool) {
  namespace j = nlohmann;
  j::json p;
  p["tool"] = tool;
  p["software_version"] = EXOTUNE_VERSION;
  p["created_utc"] = UtcNow();
  p["target"] = TargetName(s.target);
  p["seed"] = s.optimizer.seed;
  p["wall_s"] = run.wall_s;
  j::json files = j::json::array();
  for (std::size_t i = 0; i < run.data.activities.size(); ++i) {
    const auto& a = run.data.activities[i];
    std::string rel = fs::path(run.data.files[i].path).lexically_relative(run.data.dir).string();
    files.push_back({{"activity", a.name},
                     {"file", rel},
                     {"sha256", run.data.files[i].sha256},
                     {"bytes", run.data.files[i].bytes},
                     {"kind", std::string(ctl::ToString(a.kind))},
                     {"weight", run.weights[i]},
                     {"seam_closed_deg", a.seam_closed_rad * kRadToDeg}});
  }
  p["data"] = {{"dir", run.data.dir}, {"hash", "SHA-256 of each file's bytes"}, {"files", files}};
  p["weights"] = j::json::object();
  for (std::size_t i = 0; i < run.data.activities.size(); ++i)
    p["weights"][run.data.activities[i].name] = run.weights[i];
  p["weights_file"] = s.weights_file.empty() ? j::json("defaults") : j::json(s.weights_file);
  const auto& t = run.problem.terms;
  const auto& v = run.fit.objective;
  p["objective"] = {
      {"definition",
       "J = c_torque*sum_a w_a*sum_b(tau_b/LoA - m_b)^2/sum_b m_b^2"
       " + c_sign*sum_a w_a*sum_b max(0, -(tau_b/LoA)*m_b)/sum_b m_b^2"
       " + c_power*sum_a w_a*(1 - SIM_power_a)"
       " + c_magnitude*sum_{a in R} w'_a*ln(rms_b(tau_b/LoA)/rms_b(m_b))^2"
       " + c_static*sum_sides(tau(zero kinematics)/s0)^2;"
       " weights normalised to sum 1 (w' over R); tau_b = commanded torque per kg at the"
       " evaluation LoA, so the law's own torque tau_b/LoA (the torque at LoA 1) tracks the"
       " full biological moment m_b; R = the magnitude reference activities"},
      {"magnitude_term",
       "not in the paper: anchors the law's one common gain (the torque is linear in the"
       " stiffnesses) so that at LoA 1 it delivers the full biological moment of R; without"
       " it stair ascent and the static term pulled the gain to ~1/3 of the walking moment"},
      {"magnitude_reference", MagnitudeReferenceNames(run)},
      {"static_at", t.static_at_basis ? "basis layer" : "law output tau_act"},
      {"power_term",
       "not in the paper: added after DESIGN.md section 4 (torque least squares alone "
       "reached a walking power SIM of ~0.78 on this data)"},
      {"coefficients",
       {{"c_torque", t.torque},
        {"c_sign", t.sign},
        {"c_power", t.power},
        {"c_magnitude", t.magnitude},
        {"c_static", t.static_torque},
        {"s0_Nm_per_kg", t.static_scale_Nm_per_kg}}},
      {"value",
       {{"total", v.total},
        {"torque", v.torque},
        {"sign", v.sign},
        {"power", v.power},
        {"magnitude", v.magnitude},
        {"static", v.static_torque}}},
      {"value_at_start", run.fit.start_objective.total}};
  const auto& o = s.optimizer;
  j::json starts = j::json::array();
  for (const auto& st : run.fit.starts)
    starts.push_back(
        {{"objective", st.objective}, {"evaluations", st.evaluations}, {"stop", st.stop}});
  p["optimizer"] = {{"name", design::OptimizerName()},
                    {"strategy",
                     "multi-start: the start point and (starts-1) SplitMix64(seed) uniform "
                     "points in the bounds, each explored by BOBYQA; the best is polished"},
                    {"coordinates", "each parameter normalised to [0, 1] over its bounds"},
                    {"starts", o.starts},
                    {"max_evals_per_start", o.max_evals_per_start},
                    {"explore_ftol_rel", o.explore_ftol_rel},
                    {"polish_max_evals", o.polish_max_evals},
                    {"polish_ftol_rel", o.polish_ftol_rel},
                    {"polish_xtol_abs", o.polish_xtol_abs},
                    {"evaluations", run.fit.evaluations},
                    {"polish_stop", run.fit.polish_stop},
                    {"runs", starts}};
  const auto fe = run.problem.eval;
  const auto re = ReportEvalOptions();
  p["evaluation"] = {
      {"law", "Controller::Tick with its 10 Hz velocity and 5 Hz torque filters in the loop"},
      {"rate_hz", fe.rate_hz},
      {"body_mass_kg", fe.body_mass_kg},
      {"loa", fe.loa},
      {"fit_strides", fe.strides},
      {"fit_warmup_strides", fe.warmup_strides},
      {"report_strides", re.strides},
      {"report_warmup_strides", re.warmup_strides},
      {"imu_noise_seed", fe.seed}};
  j::json fitted = j::json::array();
  for (std::size_t i = 0; i < run.problem.free.size(); ++i) {
    const auto& f = run.problem.free[i];
    fitted.push_back({{"name", f.name},
                      {"unit", std::string(ctl::Spec(f.ids.front()).unit)},
                      {"min", f.min},
                      {"max", f.max},
                      {"start", run.problem.start[i]},
                      {"value", run.fit.x[i]}});
  }
  p["fitted"] = fitted;
  p["free_option"] = s.free_list.empty() ? j::json(nullptr) : j::json(s.free_list);
  p["bounds_file"] = s.bounds_file.empty() ? j::json("table") : j::json(s.bounds_file);
  p["start"] = run.start_source;
  p["base_params"] = run.params_source;
  if (!run.base_provenance.is_null()) p["base_provenance"] = run.base_provenance;
  p["result"] = SummaryJson(run)["activities"];
  return p;
}

nlohmann::json SummaryJson(const FitRun& run) {
  nlohmann::json j = ResultsJson(run.results);
  for (auto& a : j["activities"]) {
    a["paper_sim_power"] = PaperSimPowerText(a["name"].get<std::string>());
    for (std::size_t i = 0; i < run.data.activities.size(); ++i) {
      if (run.data.activities[i].name == a["name"]) a["weight"] = run.weights[i];
    }
    if (a["kind"] == "sit-to-stand" || a["kind"] == "stand-to-sit")
      a["reference"] = "against an estimated moment";
  }
  j["objective"] = run.fit.objective.total;
  j["wall_s"] = run.wall_s;
  return j;
}

void PrintFitReport(const FitRun& run, const FitSetup& s, const char* title) {
  std::printf("%s\n", title);
  std::printf("data: %s (%zu activities)   base parameters: %s   start: %s   seed %llu\n",
              run.data.dir.c_str(), run.data.activities.size(), run.params_source.c_str(),
              run.start_source.c_str(), static_cast<unsigned long long>(s.optimizer.seed));
  std::printf("weights:");
  for (std::size_t i = 0; i < run.weights.size(); ++i) {
    if (run.weights[i] > 0.0)
      std::printf(" %s=%g", run.data.activities[i].name.c_str(), run.weights[i]);
  }
  std::printf(
      "\nobjective: paper terms (torque tracking of the full moment by the law's own "
      "torque = commanded/LoA, sign mismatch, static torque)%s%s\n",
      run.problem.terms.power > 0.0
          ? " + a power-match term (1 - power SIM; not in the paper, DESIGN.md section 4)"
          : "",
      run.problem.terms.magnitude > 0.0
          ? " + a magnitude term (the law's RMS torque at LoA 1 = the biological moment's on "
            "the reference activities; not in the paper)"
          : "");
  std::printf("fitted:");
  for (std::size_t i = 0; i < run.problem.free.size(); ++i) {
    const auto& f = run.problem.free[i];
    const auto& spec = ctl::Spec(f.ids.front());
    std::printf(" %s=%.4g %s", f.name.c_str(), run.fit.x[i] * spec.display_scale,
                std::string(spec.display_unit).c_str());
    if (i + 1 < run.problem.free.size()) std::printf(",");
  }
  std::printf(
      "\n\nSIM with the fitted set (mass %.0f kg, LoA %.2f, %.0f Hz, filters in the loop; "
      "paper = its in-silico Table I)\n",
      ReportEvalOptions().body_mass_kg, ReportEvalOptions().loa, ReportEvalOptions().rate_hz);
  PrintTableI(run.results, /*with_paper=*/true);
  for (const auto& a : run.data.activities) {
    if (a.seam_closed_rad * kRadToDeg > 5.0)
      std::printf(
          "note: %s's mean curve is not closed (%.0f deg gap, blended over the last 15 %% "
          "of the cycle by the reader); that limits its SIM\n",
          a.name.c_str(), a.seam_closed_rad * kRadToDeg);
  }
  const auto& v = run.fit.objective;
  std::printf(
      "\nobjective %.6g (torque %.4g, sign %.4g, power %.4g, magnitude %.4g, static %.4g; at "
      "start %.6g)\n",
      v.total, v.torque, v.sign, v.power, v.magnitude, v.static_torque,
      run.fit.start_objective.total);
  std::printf("%s, %d starts, %d evaluations, polish: %s, wall %.2f s\n",
              design::OptimizerName().c_str(), s.optimizer.starts, run.fit.evaluations,
              run.fit.polish_stop.c_str(), run.wall_s);
}

void CheckOutputPath(const std::string& out) {
  if (out.empty()) throw FitInputError("--out is empty");
  const fs::path p(out);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw FitInputError("output folder '" + dir.string() + "' does not exist");
  if (fs::is_directory(p, ec)) throw FitInputError("--out '" + out + "' is a folder");
}

}  // namespace exotune::design_cli
