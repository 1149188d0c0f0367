#include "exotune/io/normative_csv.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace exotune::io {
namespace ctl = exotune::controller;
namespace fs = std::filesystem;

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.pop_back();
    while (!cell.empty() && cell.front() == ' ') cell.erase(cell.begin());
    out.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

struct Table {
  std::vector<std::string> header;
  std::map<std::string, std::vector<double>> cols;
  bool Has(const std::string& c) const { return cols.count(c) != 0; }
};

Table ReadTable(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open '" + path + "'");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("'" + path + "' is empty");
  Table t;
  t.header = SplitCsvLine(line);
  for (const auto& h : t.header) {
    if (h.empty()) throw std::runtime_error("'" + path + "': empty column name in the header");
    t.cols[h];
  }
  std::size_t row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    const auto cells = SplitCsvLine(line);
    if (cells.size() != t.header.size()) {
      throw std::runtime_error("'" + path + "' row " + std::to_string(row) + ": " +
                               std::to_string(cells.size()) + " cells, header has " +
                               std::to_string(t.header.size()));
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double v = std::nan("");
      if (!cells[c].empty() && cells[c] != "NaN" && cells[c] != "nan") {
        char* end = nullptr;
        v = std::strtod(cells[c].c_str(), &end);
        if (end == cells[c].c_str() || *end != '\0' || !std::isfinite(v)) {
          throw std::runtime_error("'" + path + "' row " + std::to_string(row) + ", column '" +
                                   t.header[c] + "': not a number: '" + cells[c] + "'");
        }
      }
      t.cols[t.header[c]].push_back(v);
    }
  }
  return t;
}

ctl::ActivityKind KindFromName(const std::string& stem) {
  auto has = [&](const char* s) { return stem.find(s) != std::string::npos; };
  if (has("sit_to_stand")) return ctl::ActivityKind::kSitToStand;
  if (has("stand_to_sit")) return ctl::ActivityKind::kStandToSit;
  if (has("descent")) return ctl::ActivityKind::kDescent;
  return ctl::ActivityKind::kGait;
}

}  // namespace

ctl::NormativeActivity ReadNormativeCsv(const std::string& path) {
  const Table t = ReadTable(path);
  const std::string where = "'" + path + "'";
  auto require = [&](const std::string& c) -> const std::vector<double>& {
    if (!t.Has(c)) throw std::runtime_error(where + ": missing required column '" + c + "'");
    return t.cols.at(c);
  };
  auto finite_col = [&](const std::string& c, const std::vector<double>& v) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        throw std::runtime_error(where + " row " + std::to_string(i + 2) + ", column '" + c +
                                 "': empty or not finite");
      }
    }
  };
  const auto& phase = require("phase");
  if (phase.size() < 4) throw std::runtime_error(where + ": fewer than 4 rows");
  finite_col("phase", phase);
  for (std::size_t i = 1; i < phase.size(); ++i) {
    if (!(phase[i] > phase[i - 1])) {
      throw std::runtime_error(where + " row " + std::to_string(i + 2) +
                               ": phase is not increasing");
    }
  }
  if (std::abs(phase.front()) > 1e-6 || std::abs(phase.back() - 1.0) > 1e-6)
    throw std::runtime_error(where + ": phase must run from 0 to 1");

  ctl::NormativeActivity a;
  a.source = path;
  a.name = fs::path(path).stem().string();
  a.kind = KindFromName(a.name);
  // Synthetic (synthesised from published descriptions, not measured): by its name, or
  // by a `synthetic` column of 1 in every row, so the label travels with the content.
  a.synthetic = a.name.find("synthetic") != std::string::npos;
  if (t.Has("synthetic")) {
    const auto& flag = t.cols.at("synthetic");
    for (std::size_t i = 0; i < flag.size(); ++i) {
      if (!(flag[i] == 0.0 || flag[i] == 1.0) || flag[i] != flag.front()) {
        throw std::runtime_error(where + " row " + std::to_string(i + 2) +
                                 ", column 'synthetic': must be 0 or 1, the same in every row");
      }
    }
    a.synthetic = a.synthetic || flag.front() == 1.0;
  }
  const char* time_col = t.Has("stride_time_s") ? "stride_time_s" : "cycle_time_s";
  const auto& time = require(time_col);
  a.cycle_time_s = time.front();
  if (!(a.cycle_time_s > 0.1 && a.cycle_time_s < 20.0))
    throw std::runtime_error(where + ": " + time_col + " = " + std::to_string(a.cycle_time_s) +
                             " s is not a plausible duration (0.1 .. 20 s)");
  a.phase = phase;

  // Angles: any two of hip, thigh, pelvis give the third (hip = thigh - pelvis).
  const bool has_hip = t.Has("hip_angle_deg");
  const bool has_thigh = t.Has("thigh_angle_deg");
  const bool has_pelvis = t.Has("pelvis_or_torso_angle_deg");
  if (int(has_hip) + int(has_thigh) + int(has_pelvis) < 2) {
    throw std::runtime_error(where +
                             ": needs at least two of hip_angle_deg, thigh_angle_deg and "
                             "pelvis_or_torso_angle_deg (the law uses thigh and torso angles)");
  }
  const std::size_t n = phase.size();
  std::vector<double> hip(n), thigh(n), pelvis(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double h = has_hip ? t.cols.at("hip_angle_deg")[i] : std::nan("");
    const double th = has_thigh ? t.cols.at("thigh_angle_deg")[i] : std::nan("");
    const double pv = has_pelvis ? t.cols.at("pelvis_or_torso_angle_deg")[i] : std::nan("");
    thigh[i] = has_thigh ? th : h + pv;
    pelvis[i] = has_pelvis ? pv : th - h;
    hip[i] = has_hip ? h : th - pv;
  }
  finite_col("thigh_angle_deg", thigh);
  finite_col("pelvis_or_torso_angle_deg", pelvis);
  finite_col("hip_angle_deg", hip);
  const auto& moment = require("hip_moment_Nm_per_kg");
  const bool single =
      a.kind == ctl::ActivityKind::kSitToStand || a.kind == ctl::ActivityKind::kStandToSit;
  std::size_t valid_moments = 0;
  for (double m : moment) valid_moments += std::isfinite(m) ? 1 : 0;
  if (valid_moments < 4) throw std::runtime_error(where + ": hip_moment_Nm_per_kg has no data");
  if (!single) finite_col("hip_moment_Nm_per_kg", moment);

  a.hip_rad.resize(n);
  a.thigh_rad.resize(n);
  a.torso_rad.resize(n);
  a.moment_Nm_per_kg = moment;
  for (std::size_t i = 0; i < n; ++i) {
    a.hip_rad[i] = hip[i] * kDegToRad;
    a.thigh_rad[i] = thigh[i] * kDegToRad;
    a.torso_rad[i] = -pelvis[i] * kDegToRad;  // forward lean positive = anterior tilt
  }

  // Cyclic curves: close the seam, then build the contralateral side by shifting the
  // closed curve by the contralateral foot-strike phase. (The files' own *_contra_*
  // columns are that shift of the unclosed curve, so they carry the seam mid-cycle.)
  a.contra_strike_phase =
      t.Has("contra_foot_strike_phase") ? t.cols.at("contra_foot_strike_phase").front() : 0.5;
  if (!(a.contra_strike_phase > 0.0 && a.contra_strike_phase < 1.0))
    throw std::runtime_error(where + ": contra_foot_strike_phase must lie in (0, 1)");
  if (!single) {
    constexpr double kBlend = 0.15;  // share of the cycle the gap is spread over
    auto close = [&](std::vector<double>& v) {
      const double gap = v.front() - v.back();
      for (std::size_t i = 0; i < n; ++i) {
        const double x = (phase[i] - (1.0 - kBlend)) / kBlend;
        if (x <= 0.0) continue;
        const double s = x >= 1.0 ? 1.0 : x * x * (3.0 - 2.0 * x);  // smoothstep
        v[i] += s * gap;
      }
      return std::abs(gap);
    };
    a.seam_closed_rad = std::max({close(a.hip_rad), close(a.thigh_rad), close(a.torso_rad)});
    close(a.moment_Nm_per_kg);
    auto shifted = [&](const std::vector<double>& v) {
      std::vector<double> out(n);
      const std::size_t m = n - 1;  // unique points of the closed cycle
      for (std::size_t i = 0; i < n; ++i) {
        const double ph = std::fmod(phase[i] + a.contra_strike_phase, 1.0) * double(m);
        const auto k = static_cast<std::size_t>(ph);
        const double f = ph - double(k);
        out[i] = v[k % m] * (1.0 - f) + v[(k + 1) % m] * f;
      }
      return out;
    };
    a.thigh_contra_rad = shifted(a.thigh_rad);
    a.hip_contra_rad = shifted(a.hip_rad);
    a.moment_contra_Nm_per_kg = shifted(a.moment_Nm_per_kg);
  } else {
    // Single movements: both sides measured, or the same curve for both.
    auto col_or = [&](const char* c, const std::vector<double>& fallback, double scale) {
      if (!t.Has(c)) return fallback;
      std::vector<double> v = t.cols.at(c);
      for (auto& x : v) x *= scale;
      return v;
    };
    a.thigh_contra_rad = col_or("thigh_angle_contra_deg", a.thigh_rad, kDegToRad);
    a.hip_contra_rad = col_or("hip_angle_contra_deg", a.hip_rad, kDegToRad);
    a.moment_contra_Nm_per_kg = col_or("hip_moment_contra_Nm_per_kg", a.moment_Nm_per_kg, 1.0);
    finite_col("thigh_angle_contra_deg", a.thigh_contra_rad);
  }
  // Plausibility of units: angles in degrees, moments in N·m/kg.
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(thigh[i]) > 180.0 || std::abs(pelvis[i]) > 180.0) {
      throw std::runtime_error(where + " row " + std::to_string(i + 2) +
                               ": an angle beyond 180 deg; angles must be in degrees");
    }
    if (std::isfinite(moment[i]) && std::abs(moment[i]) > 10.0) {
      throw std::runtime_error(where + " row " + std::to_string(i + 2) +
                               ": |hip moment| > 10 N·m/kg; moments must be per kg of body mass");
    }
  }
  return a;
}

std::vector<ctl::NormativeActivity> ReadNormativeDir(const std::string& dir,
                                                     std::vector<std::string>* skipped) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error("'" + dir + "' is not a directory");
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  std::vector<ctl::NormativeActivity> out;
  for (const auto& f : files) {
    std::ifstream in(f);
    std::string header;
    std::getline(in, header);
    const auto cols = SplitCsvLine(header);
    if (std::find(cols.begin(), cols.end(), "phase") == cols.end()) {
      if (skipped) skipped->push_back(f + ": no 'phase' column (not a phase-normalised activity)");
      continue;
    }
    out.push_back(ReadNormativeCsv(f));
  }
  if (out.empty()) throw std::runtime_error("'" + dir + "' holds no normative activity CSV");
  return out;
}

}  // namespace exotune::io
