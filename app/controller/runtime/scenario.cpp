// Scenario files and the normative-data player (scenario.hpp).
//
// Cyclic activities are played stride by stride: stride k lasts T*(1 + 0.03 v n) and
// scales the curves' excursion around their mean by (1 + 0.05 v n), with a per-side
// angle offset of 0.01 v n rad (n standard normal, v the scenario's `variability`,
// each clamped to 3 sigma); the stride parameters are blended across the stride with a
// smoothstep so the angles stay smooth. Each activity starts from the previous one's
// end posture and blends into its own over 0.8 s (C1-continuous), so the law never
// sees an angle jump the wearer could not make.
#include "runtime/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <exotune/io/normative_csv.hpp>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace exotune::runtime {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBlend_s = 0.8;
constexpr double kDiff_s = 0.001;

double Smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double CatmullRom(double p0, double p1, double p2, double p3, double t) {
  return 0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t +
                (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
}

// Samples v at uniform phases 0..1; cyclic curves have first row == last row.
double Interp(const std::vector<double>& v, double ph, bool cyclic) {
  const std::size_t n = v.size();
  if (cyclic) {
    const std::size_t m = n - 1;
    double x = (ph - std::floor(ph)) * double(m);
    const auto k = std::min(static_cast<std::size_t>(x), m - 1);
    const double t = x - double(k);
    return CatmullRom(v[(k + m - 1) % m], v[k % m], v[(k + 1) % m], v[(k + 2) % m], t);
  }
  const double x = std::clamp(ph, 0.0, 1.0) * double(n - 1);
  const auto k = std::min(static_cast<std::size_t>(x), n - 2);
  const double t = x - double(k);
  auto at = [&](std::ptrdiff_t i) {
    return v[static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(i, 0, std::ptrdiff_t(n) - 1))];
  };
  const auto ki = static_cast<std::ptrdiff_t>(k);
  return CatmullRom(at(ki - 1), at(ki), at(ki + 1), at(ki + 2), t);
}

// Linear, NaN (no data) read as 0.
double InterpMoment(const std::vector<double>& v, double ph, bool cyclic) {
  const std::size_t n = v.size();
  double x = cyclic ? ph - std::floor(ph) : std::clamp(ph, 0.0, 1.0);
  x *= double(n - 1);
  const auto k = std::min(static_cast<std::size_t>(x), n - 2);
  const double t = x - double(k);
  const double a = std::isfinite(v[k]) ? v[k] : 0.0;
  const double b = std::isfinite(v[k + 1]) ? v[k + 1] : 0.0;
  return a * (1.0 - t) + b * t;
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (std::size_t i = 0; i + 1 < v.size(); ++i) s += v[i];
  return v.size() > 1 ? s / double(v.size() - 1) : 0.0;
}

// Deterministic normal deviates (xorshift64* + Box-Muller), clamped to 3 sigma.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed * 2685821657736338717ull + 0x9E3779B97F4A7C15ull) {}
  double Gauss() {
    const double u1 = (double(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    const double u2 = (double(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
    return std::clamp(std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2), -3.0, 3.0);
  }

 private:
  std::uint64_t Next() {
    s_ ^= s_ >> 12;
    s_ ^= s_ << 25;
    s_ ^= s_ >> 27;
    return s_ * 2685821657736338717ull;
  }
  std::uint64_t s_;
};

std::vector<std::string> Words(const std::string& line) {
  std::vector<std::string> w;
  std::istringstream in(line.substr(0, line.find('#')));
  for (std::string s; in >> s;) w.push_back(s);
  return w;
}

double Number(const std::string& s, const std::string& where, const char* what) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || !std::isfinite(v))
    throw std::runtime_error(where + ": " + what + " '" + s + "' is not a number");
  return v;
}

}  // namespace

std::string_view ToString(FaultKind k) {
  switch (k) {
    case FaultKind::kImuDropout:
      return "imu_dropout";
    case FaultKind::kImuCorrupt:
      return "imu_corrupt";
    case FaultKind::kImuLost:
      return "imu_lost";
    case FaultKind::kImuFilterInvalid:
      return "imu_filter_invalid";
    case FaultKind::kImuStuck:
      return "imu_stuck";
    case FaultKind::kCanReplyLoss:
      return "can_reply_loss";
    case FaultKind::kMotorOverTemp:
      return "motor_overtemp";
    case FaultKind::kMotorError:
      return "motor_error";
    case FaultKind::kCanDown:
      return "can_down";
    case FaultKind::kCanPassive:
      return "can_passive";
    case FaultKind::kCanBusOff:
      return "can_bus_off";
    case FaultKind::kCanReplyCorrupt:
      return "can_reply_corrupt";
    case FaultKind::kCanStranger:
      return "can_stranger";
  }
  return "unknown";
}

bool ParseFaultKind(std::string_view name, FaultKind* out) {
  for (int i = 0; i <= static_cast<int>(FaultKind::kCanStranger); ++i) {
    const auto k = static_cast<FaultKind>(i);
    if (ToString(k) == name) {
      *out = k;
      return true;
    }
  }
  return false;
}

ScheduledFault ParseFaultSpec(double at_s, const std::vector<std::string>& w) {
  const std::string where = "fault '" + (w.empty() ? std::string() : w[0]) + "'";
  if (w.empty()) throw std::runtime_error("a fault needs a kind");
  ScheduledFault f;
  f.at_s = at_s;
  if (!ParseFaultKind(w[0], &f.kind))
    throw std::runtime_error(where +
                             ": unknown kind (imu_dropout, imu_corrupt, imu_lost, "
                             "imu_filter_invalid, imu_stuck, can_reply_loss, motor_overtemp, "
                             "motor_error, can_down, can_passive, can_bus_off, "
                             "can_reply_corrupt, can_stranger)");
  std::size_t i = 1;
  const bool imu = f.kind <= FaultKind::kImuStuck;
  const bool bus_wide = f.kind == FaultKind::kCanDown || f.kind == FaultKind::kCanPassive ||
                        f.kind == FaultKind::kCanBusOff || f.kind == FaultKind::kCanStranger;
  if (!bus_wide) {
    if (w.size() < 2) throw std::runtime_error(where + ": needs a target");
    const std::string& t = w[1];
    if (t == "left") {
      f.target = 0;
    } else if (t == "right") {
      f.target = 1;
    } else if (t == "torso" && imu) {
      f.target = 2;
    } else {
      throw std::runtime_error(where + ": target '" + t + "' is not " +
                               (imu ? "left, right or torso" : "left or right"));
    }
    i = 2;
  }
  if (i < w.size()) {
    f.duration_s = Number(w[i], where, "duration");
    if (!(f.duration_s > 0.0)) throw std::runtime_error(where + ": duration must be > 0");
    ++i;
  }
  if (f.kind == FaultKind::kImuCorrupt) f.code = 1;
  if (f.kind == FaultKind::kCanStranger) f.code = 3;
  if (f.kind == FaultKind::kMotorError && i < w.size()) {
    const double c = Number(w[i], where, "error code");
    if (!(c >= 1 && c <= 255 && c == std::floor(c)))
      throw std::runtime_error(where + ": error code must be 1..255");
    f.code = static_cast<int>(c);
    ++i;
  } else if ((f.kind == FaultKind::kImuCorrupt || f.kind == FaultKind::kCanReplyCorrupt) &&
             i < w.size()) {
    const double c = Number(w[i], where, "one in N");
    if (!(c >= 1 && c <= 1000 && c == std::floor(c)))
      throw std::runtime_error(where + ": one in N must be a whole number in 1..1000");
    f.code = static_cast<int>(c);
    ++i;
  } else if (f.kind == FaultKind::kCanStranger && i < w.size()) {
    const double c = Number(w[i], where, "motor ID");
    if (!(c >= 0 && c <= 255 && c == std::floor(c)))
      throw std::runtime_error(where + ": motor ID must be 0..255");
    f.code = static_cast<int>(c);
    ++i;
  }
  if (i < w.size()) throw std::runtime_error(where + ": unexpected '" + w[i] + "'");
  return f;
}

std::string Scenario::DefaultText() {
  return "# built-in demo scenario (app/controller/README.md)\n"
         "seed 1\n"
         "stand 5\n"
         "walk slow 15\n"
         "walk natural 15\n"
         "walk fast 10\n"
         "stand 3\n"
         "stairs up 12\n"
         "stand 2\n"
         "stairs down 12\n"
         "stand 2\n"
         "stand_to_sit 3\n"
         "sit 4\n"
         "sit_to_stand 3\n"
         "repeat\n";
}

Scenario Scenario::FromFile(const std::string& path, const std::string& normative_dir) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open scenario file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return FromText(ss.str(), normative_dir, path);
}

Scenario Scenario::FromText(const std::string& text, const std::string& normative_dir,
                            const std::string& name) {
  Scenario sc;
  sc.activities_ = io::ReadNormativeDir(normative_dir);
  auto find = [&](const std::string& stem, const std::string& where) {
    for (std::size_t i = 0; i < sc.activities_.size(); ++i) {
      if (sc.activities_[i].name == stem) return static_cast<int>(i);
    }
    throw std::runtime_error(where + ": normative activity '" + stem + "' not found in " +
                             normative_dir);
  };
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  double t = 0.0;
  bool repeat_seen = false;
  while (std::getline(in, line)) {
    ++lineno;
    const std::vector<std::string> w = Words(line);
    if (w.empty()) continue;
    const std::string where = name + ":" + std::to_string(lineno);
    if (repeat_seen) throw std::runtime_error(where + ": 'repeat' must be the last line");
    auto need = [&](std::size_t n, const char* usage) {
      if (w.size() != n) throw std::runtime_error(where + ": usage: " + usage);
    };
    auto duration = [&](const std::string& s) {
      const double d = Number(s, where, "duration");
      if (!(d > 0.0 && d <= 36000.0))
        throw std::runtime_error(where + ": duration must be in (0, 36000] s");
      return d;
    };
    const std::string& k = w[0];
    Segment seg;
    if (k == "seed") {
      need(2, "seed N");
      const double v = Number(w[1], where, "seed");
      if (!(v >= 0 && v == std::floor(v))) throw std::runtime_error(where + ": seed must be >= 0");
      sc.seed_ = static_cast<std::uint64_t>(v);
      continue;
    } else if (k == "variability") {
      need(2, "variability X");
      sc.variability_ = Number(w[1], where, "variability");
      if (!(sc.variability_ >= 0.0 && sc.variability_ <= 3.0))
        throw std::runtime_error(where + ": variability must be in [0, 3]");
      continue;
    } else if (k == "mass") {
      need(2, "mass KG");
      sc.mass_kg_ = Number(w[1], where, "mass");
      if (!(sc.mass_kg_ > 20.0 && sc.mass_kg_ < 250.0))
        throw std::runtime_error(where + ": mass must be in (20, 250) kg");
      continue;
    } else if (k == "at") {
      if (w.size() < 3) throw std::runtime_error(where + ": usage: at T KIND [TARGET] [DURATION]");
      const double at = Number(w[1], where, "time");
      if (!(at >= 0.0)) throw std::runtime_error(where + ": time must be >= 0");
      try {
        sc.faults_.push_back(ParseFaultSpec(at, {w.begin() + 2, w.end()}));
      } catch (const std::runtime_error& e) {
        throw std::runtime_error(where + ": " + e.what());
      }
      continue;
    } else if (k == "repeat") {
      need(1, "repeat");
      repeat_seen = true;
      continue;
    } else if (k == "stand") {
      need(2, "stand SECONDS");
      seg.label = "stand";
      seg.duration_s = duration(w[1]);
    } else if (k == "sit") {
      need(2, "sit SECONDS");
      seg.label = "sit";
      seg.duration_s = duration(w[1]);
      const auto& a = sc.activities_[std::size_t(find("opencap_sit_to_stand", where))];
      seg.thigh_rad = 0.5 * (a.thigh_rad.front() + a.thigh_contra_rad.front());
      seg.torso_rad = a.torso_rad.front();
    } else if (k == "walk") {
      need(3, "walk very_slow|slow|natural|medium|fast SECONDS");
      const std::string& s = w[1];
      const char* stem = s == "very_slow" ? "bovi2011_adult_walk_speedXS"
                         : s == "slow"    ? "bovi2011_adult_walk_speedS"
                         : s == "natural" ? "bovi2011_adult_walk_natural"
                         : s == "medium"  ? "bovi2011_adult_walk_speedM"
                         : s == "fast"    ? "bovi2011_adult_walk_speedL"
                                          : nullptr;
      if (!stem)
        throw std::runtime_error(where + ": speed '" + s +
                                 "' is not very_slow, slow, natural, medium or fast");
      seg.label = "walk " + s;
      seg.activity = find(stem, where);
      seg.cyclic = true;
      seg.duration_s = duration(w[2]);
    } else if (k == "stairs") {
      need(3, "stairs up|down SECONDS");
      if (w[1] != "up" && w[1] != "down")
        throw std::runtime_error(where + ": stairs direction must be up or down");
      seg.label = "stairs " + w[1];
      seg.activity = find(
          w[1] == "up" ? "bovi2011_adult_stair_ascent" : "bovi2011_adult_stair_descent", where);
      seg.cyclic = true;
      seg.duration_s = duration(w[2]);
    } else if (k == "sit_to_stand" || k == "stand_to_sit") {
      if (w.size() > 2) throw std::runtime_error(where + ": usage: " + k + " [SECONDS]");
      seg.label = k;
      seg.activity =
          find(k == "sit_to_stand" ? "opencap_sit_to_stand" : "opencap_stand_to_sit", where);
      seg.single = true;
      const double T = sc.activities_[std::size_t(seg.activity)].cycle_time_s;
      seg.duration_s = w.size() == 2 ? std::max(duration(w[1]), T) : T + 0.5;
    } else {
      throw std::runtime_error(where + ": unknown activity '" + k +
                               "' (stand, walk, stairs, sit, sit_to_stand, stand_to_sit, "
                               "seed, variability, mass, at, repeat)");
    }
    seg.t0_s = t;
    t += seg.duration_s;
    sc.segments_.push_back(std::move(seg));
  }
  if (sc.segments_.empty()) throw std::runtime_error(name + ": no activities");
  sc.duration_s_ = t;
  sc.repeat_ = repeat_seen;
  sc.Build(sc.activities_);
  return sc;
}

void Scenario::Build(const std::vector<controller::NormativeActivity>& data) {
  Rng rng(seed_);
  const double v = variability_;
  for (Segment& s : segments_) {
    if (!s.cyclic) continue;
    const double T = data[std::size_t(s.activity)].cycle_time_s;
    double t = 0.0;
    // One stride past the end so every stride has a successor to blend toward.
    while (true) {
      s.stride_t0_s.push_back(t);
      const double Tk = T * (1.0 + 0.03 * v * rng.Gauss());
      s.stride_T_s.push_back(Tk);
      s.amp.push_back(1.0 + 0.05 * v * rng.Gauss());
      s.offset_l.push_back(0.01 * v * rng.Gauss());
      s.offset_r.push_back(0.01 * v * rng.Gauss());
      if (t > s.duration_s) break;
      t += Tk;
    }
  }
}

Scenario::Pose Scenario::PoseAt(const Segment& s, double t_s, BodyState* st) const {
  Pose p;
  const double tau = t_s - s.t0_s;
  if (s.activity < 0) {
    // Quiet posture with a little sway (well inside the calibration's 2 degrees).
    const double sway = 0.002 * std::sin(2.0 * kPi * 0.23 * tau);
    p.thigh = {s.thigh_rad + sway, s.thigh_rad + sway};
    p.torso = s.torso_rad - 0.5 * sway;
    return p;
  }
  const auto& a = activities_[std::size_t(s.activity)];
  if (s.single) {
    const double ph = std::clamp(tau / a.cycle_time_s, 0.0, 1.0);
    p.thigh = {Interp(a.thigh_rad, ph, false), Interp(a.thigh_contra_rad, ph, false)};
    p.torso = Interp(a.torso_rad, ph, false);
    p.moment = {InterpMoment(a.moment_Nm_per_kg, ph, false),
                InterpMoment(a.moment_contra_Nm_per_kg, ph, false)};
    return p;
  }
  // Cyclic: the stride that contains tau.
  const auto it = std::upper_bound(s.stride_t0_s.begin(), s.stride_t0_s.end(), tau);
  std::size_t k = it == s.stride_t0_s.begin() ? 0 : std::size_t(it - s.stride_t0_s.begin()) - 1;
  k = std::min(k, s.stride_t0_s.size() - 2);
  const double Tk = s.stride_T_s[k];
  const double ph = std::max(0.0, (tau - s.stride_t0_s[k]) / Tk);
  const double w = Smoothstep(ph);
  auto blend = [&](const std::vector<double>& v) { return v[k] + w * (v[k + 1] - v[k]); };
  const double amp = blend(s.amp);
  const double ml = Mean(a.thigh_rad), mr = Mean(a.thigh_contra_rad), mt = Mean(a.torso_rad);
  p.thigh = {ml + amp * (Interp(a.thigh_rad, ph, true) - ml) + blend(s.offset_l),
             mr + amp * (Interp(a.thigh_contra_rad, ph, true) - mr) + blend(s.offset_r)};
  p.torso = mt + amp * (Interp(a.torso_rad, ph, true) - mt);
  p.moment = {InterpMoment(a.moment_Nm_per_kg, ph, true),
              InterpMoment(a.moment_contra_Nm_per_kg, ph, true)};
  if (st) {
    // Left strikes at phase 0 of each stride, right at the contralateral strike phase.
    st->since_strike_s[0] = tau - s.stride_t0_s[k];
    const double c = a.contra_strike_phase;
    if (ph >= c) {
      st->since_strike_s[1] = (ph - c) * Tk;
    } else if (k > 0) {
      st->since_strike_s[1] = (ph + 1.0 - c) * Tk;
    }
    if (a.kind == controller::ActivityKind::kDescent) {
      st->strike_thigh_mps2 = 10.0;
      st->strike_pelvis_mps2 = 15.0;
    } else if (a.name.find("ascent") != std::string::npos) {
      st->strike_thigh_mps2 = 30.0;
      st->strike_pelvis_mps2 = 5.0;
    } else {
      st->strike_thigh_mps2 = 40.0;
      st->strike_pelvis_mps2 = 5.0;
    }
  }
  return p;
}

BodyState Scenario::At(double t_s) const {
  auto pose = [&](double t, BodyState* st) {
    if (repeat_) {
      t = std::fmod(t, duration_s_);
      if (t < 0.0) t += duration_s_;
    } else {
      t = std::clamp(t, 0.0, duration_s_);
    }
    auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                               [](double x, const Segment& s) { return x < s.t0_s; });
    std::size_t i = it == segments_.begin() ? 0 : std::size_t(it - segments_.begin()) - 1;
    const Segment& s = segments_[i];
    if (st) st->segment = static_cast<int>(i);
    Pose p = PoseAt(s, t, st);
    const double tau = t - s.t0_s;
    const bool has_prev = i > 0 || repeat_;
    if (has_prev && tau < kBlend_s) {
      const Segment& prev = segments_[i > 0 ? i - 1 : segments_.size() - 1];
      const Pose q = PoseAt(prev, prev.t0_s + prev.duration_s, nullptr);
      const double w = Smoothstep(tau / kBlend_s);
      for (int j = 0; j < 2; ++j) {
        p.thigh[std::size_t(j)] =
            q.thigh[std::size_t(j)] + w * (p.thigh[std::size_t(j)] - q.thigh[std::size_t(j)]);
        p.moment[std::size_t(j)] =
            q.moment[std::size_t(j)] + w * (p.moment[std::size_t(j)] - q.moment[std::size_t(j)]);
      }
      p.torso = q.torso + w * (p.torso - q.torso);
    }
    return p;
  };
  BodyState b;
  const Pose p0 = pose(t_s, &b);
  const Pose pm = pose(t_s - kDiff_s, nullptr);
  const Pose pp = pose(t_s + kDiff_s, nullptr);
  for (std::size_t j = 0; j < 2; ++j) {
    b.thigh_rad[j] = p0.thigh[j];
    b.thigh_vel_rad_s[j] = (pp.thigh[j] - pm.thigh[j]) / (2.0 * kDiff_s);
    b.thigh_acc_rad_s2[j] = (pp.thigh[j] - 2.0 * p0.thigh[j] + pm.thigh[j]) / (kDiff_s * kDiff_s);
    b.moment_Nm_per_kg[j] = p0.moment[j];
  }
  b.torso_rad = p0.torso;
  b.torso_vel_rad_s = (pp.torso - pm.torso) / (2.0 * kDiff_s);
  for (std::size_t j = 0; j < 2; ++j) {
    b.hip_rad[j] = b.thigh_rad[j] + b.torso_rad;
    b.hip_vel_rad_s[j] = b.thigh_vel_rad_s[j] + b.torso_vel_rad_s;
  }
  return b;
}

}  // namespace exotune::runtime
