#include "replay_input.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "replay_log.hpp"
#include "replay_number.hpp"

namespace exotune::replay {
namespace {

enum class Kind : std::uint8_t {
  kIgnore,     // unknown column
  kTime,       // time_s
  kSensor,     // a sensor value: finite, unless nan_as_fault
  kStep,       // dt_s: finite and positive
  kFlag,       // 0/1 into a uint8 vector
  kStrike,     // 0/1 into an int8 vector
  kRecorded,   // any number (a recorded output, only compared)
  kLoaTarget,  // loa_target: finite, in [0, 1]
  kLoaRate,    // loa_rate_per_s: finite and positive
  kVersion,    // param_version: an integer >= 1
  kMass,       // mass_kg: in (20, 250)
  kFaultCode,  // fault_raised: 0 or a latching fault's number
};

struct ColumnSpec {
  std::string name;
  Kind kind = Kind::kIgnore;
  Column<double>* f64 = nullptr;
  Column<std::uint8_t>* u8 = nullptr;
  Column<std::int8_t>* i8 = nullptr;
  // For sensor columns: the validity flags that excuse a non-finite value (nullptr: none).
  const Column<std::uint8_t>* valid = nullptr;
};

std::string Quote(std::string_view s) {
  std::string q = "'";
  q.append(s.substr(0, 40));
  if (s.size() > 40) q += "...";
  q += "'";
  return q;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::string FormatNumber(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// The names the reader knows, bound to their destination in the log.
void Bind(ColumnSpec& c, InputLog& log) {
  const std::string_view n = c.name;
  auto sensor = [&](Column<double>* v, const Column<std::uint8_t>* valid) {
    c.kind = Kind::kSensor;
    c.f64 = v;
    c.valid = valid;
  };
  if (n == col::kTime) {
    c.kind = Kind::kTime;
    c.f64 = &log.time_s;
  } else if (n == col::kTorso) {
    sensor(&log.torso_rad, &log.torso_valid);
  } else if (n == col::kAccelVerticalTorso) {
    sensor(&log.accel_vertical_torso_mps2, &log.torso_valid);
  } else if (n == col::kDt) {
    c.kind = Kind::kStep;
    c.f64 = &log.dt_s;
  } else if (n == col::kTorsoValid) {
    c.kind = Kind::kFlag;
    c.u8 = &log.torso_valid;
  } else if (n == col::kEstop) {
    c.kind = Kind::kFlag;
    c.u8 = &log.estop;
  } else if (n == col::kLoaTarget) {
    c.kind = Kind::kLoaTarget;
    c.f64 = &log.loa_target;
  } else if (n == col::kLoaRate) {
    c.kind = Kind::kLoaRate;
    c.f64 = &log.loa_rate_per_s;
  } else if (n == col::kLimit) {
    c.kind = Kind::kRecorded;
    c.f64 = &log.recorded_limit;
  } else if (n == col::kParamVersion) {
    c.kind = Kind::kVersion;
    c.f64 = &log.param_version;
  } else if (n == col::kMass) {
    c.kind = Kind::kMass;
    c.f64 = &log.mass_kg;
  } else if (n == col::kFaultRaised) {
    c.kind = Kind::kFaultCode;
    c.f64 = &log.fault_raised;
  } else if (n == col::kLawReset || n == col::kFaultClear || n == col::kRampFrozen) {
    c.kind = Kind::kFlag;
    c.u8 = n == col::kLawReset     ? &log.law_reset
           : n == col::kFaultClear ? &log.fault_clear
                                   : &log.ramp_frozen;
  }
  for (std::size_t s = 0; s < 2; ++s) {
    if (n == col::kThigh[s]) sensor(&log.thigh_rad[s], &log.thigh_valid[s]);
    if (n == col::kAccelNormal[s]) sensor(&log.accel_normal_mps2[s], &log.thigh_valid[s]);
    if (n == col::kHipVel[s]) sensor(&log.hip_vel_rad_s[s], nullptr);
    if (n == col::kHeelStrike[s]) {
      c.kind = Kind::kStrike;
      c.i8 = &log.heel_strike[s];
    }
    if (n == col::kThighValid[s]) {
      c.kind = Kind::kFlag;
      c.u8 = &log.thigh_valid[s];
    }
    if (n == col::kTauCmd[s]) {
      c.kind = Kind::kRecorded;
      c.f64 = &log.recorded_tau_cmd_Nm[s];
    }
  }
}

}  // namespace

InputLog ParseInputLog(std::string_view text, std::string_view name, const ReadOptions& options) {
  InputLog log;
  log.name = std::string(name);
  std::size_t pos = 0;
  std::size_t line = 0;
  auto next_line = [&](std::string_view* out) {
    if (pos >= text.size()) return false;
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
    *out = text.substr(pos, end - pos);
    if (!out->empty() && out->back() == '\r') out->remove_suffix(1);
    pos = end + 1;
    ++line;
    return true;
  };

  // --- Header (after any '#' comment lines) ----------------------------------------------
  std::string_view header;
  double declared_rate_hz = 0.0;
  for (;;) {
    if (!next_line(&header)) FailInput(name, 0, "", "empty file: no header line");
    if (!header.empty() && header.front() == '#') {
      constexpr std::string_view kRate = "# rate_hz=";
      if (header.substr(0, kRate.size()) == kRate) {
        const std::string_view v = Trim(header.substr(kRate.size()));
        const auto r = std::from_chars(v.data(), v.data() + v.size(), declared_rate_hz);
        if (r.ec != std::errc() || r.ptr != v.data() + v.size() || !(declared_rate_hz > 0.0) ||
            !std::isfinite(declared_rate_hz))
          FailInput(name, line, "", "bad rate in " + Quote(header));
      }
      continue;
    }
    if (Trim(header).empty()) continue;
    break;
  }
  const std::size_t header_line = line;
  std::vector<ColumnSpec> cols;
  for (std::size_t start = 0;;) {
    const std::size_t comma = header.find(',', start);
    std::string_view field = header.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    field = Trim(field);
    if (field.size() >= 2 && field.front() == '"' && field.back() == '"')
      field = field.substr(1, field.size() - 2);
    ColumnSpec c;
    c.name = std::string(field);
    Bind(c, log);
    for (const auto& other : cols) {
      if (other.name == c.name && c.kind != Kind::kIgnore)
        FailInput(name, header_line, c.name, "column appears twice in the header");
    }
    cols.push_back(std::move(c));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (cols.front().kind != Kind::kTime) {
    FailInput(name, header_line, cols.front().name,
              "the first column must be time_s (the header is: " +
                  std::string(header.substr(0, 80)) + ")");
  }
  auto present = [&](std::string_view n) {
    return std::any_of(cols.begin(), cols.end(), [&](const ColumnSpec& c) { return c.name == n; });
  };
  const bool strikes_given = present(col::kHeelStrike[0]) && present(col::kHeelStrike[1]);
  std::vector<std::string_view> required = {col::kThigh[0], col::kThigh[1], col::kTorso};
  if (!strikes_given) {
    required.insert(required.end(),
                    {col::kAccelNormal[0], col::kAccelNormal[1], col::kAccelVerticalTorso});
  }
  for (std::string_view r : required) {
    if (!present(r)) {
      std::string why = "missing required column";
      if (r.find("accel") != std::string_view::npos)
        why +=
            " (the heel-strike detector needs it unless both heel_strike_l and heel_strike_r "
            "are given)";
      FailInput(name, header_line, std::string(r), why);
    }
  }
  if (present(col::kLoaTarget) != present(col::kLoaRate)) {
    const std::string_view missing = present(col::kLoaTarget) ? col::kLoaRate : col::kLoaTarget;
    FailInput(
        name, header_line, std::string(missing),
        "missing column: loa_target and loa_rate_per_s come together (the level-of-assistance "
        "request)");
  }

  // --- Rows ------------------------------------------------------------------------------
  const std::size_t expected_rows =
      static_cast<std::size_t>(
          std::count(text.begin() + static_cast<std::ptrdiff_t>(pos), text.end(), '\n')) +
      1;
  for (auto& c : cols) {
    if (c.f64) c.f64->reserve(expected_rows);
    if (c.u8) c.u8->reserve(expected_rows);
    if (c.i8) c.i8->reserve(expected_rows);
  }
  log.first_data_line = header_line + 1;
  std::string_view row;
  std::size_t blank_line = 0;  // first blank line seen (allowed only at the end)
  while (next_line(&row)) {
    if (Trim(row).empty()) {
      if (blank_line == 0) blank_line = line;
      continue;
    }
    if (blank_line != 0) FailInput(name, blank_line, "", "blank line inside the data");
    if (row.front() == '#') FailInput(name, line, "", "comment line inside the data");
    std::size_t start = 0;
    for (std::size_t j = 0; j < cols.size(); ++j) {
      if (start > row.size()) {
        FailInput(name, line, "",
                  std::to_string(j) + " fields, the header has " + std::to_string(cols.size()));
      }
      const char* b = row.data() + start;
      const char* e = static_cast<const char*>(std::memchr(b, ',', row.size() - start));
      if (e == nullptr) e = row.data() + row.size();
      start = static_cast<std::size_t>(e - row.data()) + 1;
      const ColumnSpec& c = cols[j];
      if (c.kind == Kind::kIgnore) continue;
      while (b < e && (*b == ' ' || *b == '\t')) ++b;
      const char* fe = e;
      while (fe > b && (fe[-1] == ' ' || fe[-1] == '\t')) --fe;
      if (c.f64) {
        double v = 0.0;
        const char* p = b;
        if (p < fe && *p == '+') ++p;
        if (ParseDecimal(p, fe, &v)) {  // the common case, exact and fast
          c.f64->push_back(v);
          continue;
        }
        const auto r = std::from_chars(p, fe, v);
        if (r.ec != std::errc() || r.ptr != fe || b == fe) {
          // Out-of-range literals (1e999) parse as errors; everything else is not a number.
          FailInput(
              name, line, c.name,
              b == fe ? "empty value" : "not a number: " + Quote(std::string_view(b, fe - b)));
        }
        c.f64->push_back(v);
      } else {
        const std::string_view f(b, static_cast<std::size_t>(fe - b));
        if (f != "0" && f != "1") FailInput(name, line, c.name, "must be 0 or 1, got " + Quote(f));
        if (c.u8) c.u8->push_back(f == "1" ? 1 : 0);
        if (c.i8) c.i8->push_back(f == "1" ? 1 : 0);
      }
    }
    if (start <= row.size()) {
      FailInput(name, line, "",
                "more fields than the header's " + std::to_string(cols.size()) + " columns");
    }
    ++log.rows;
  }
  const std::size_t n = log.rows;
  if (n < 2) FailInput(name, 0, "", "a log needs at least two data rows to have a rate");

  // --- Values: finite, unless excused ------------------------------------------------------
  for (const ColumnSpec& c : cols) {
    if (c.kind == Kind::kTime || c.kind == Kind::kStep) {
      for (std::size_t i = 0; i < n; ++i) {
        const double v = (*c.f64)[i];
        if (!std::isfinite(v)) FailInput(name, log.line_of(i), c.name, "non-finite value");
        if (c.kind == Kind::kStep && !(v > 0.0))
          FailInput(name, log.line_of(i), c.name,
                    "time step must be positive, got " + FormatNumber(v));
      }
    }
    if (c.kind == Kind::kLoaTarget || c.kind == Kind::kLoaRate) {
      // Never excused by --nan-as-fault: a request, not a sensor value.
      for (std::size_t i = 0; i < n; ++i) {
        const double v = (*c.f64)[i];
        if (!std::isfinite(v)) FailInput(name, log.line_of(i), c.name, "non-finite value");
        if (c.kind == Kind::kLoaTarget && !(v >= 0.0 && v <= 1.0))
          FailInput(name, log.line_of(i), c.name,
                    "level of assistance must be in [0, 1], got " + FormatNumber(v));
        if (c.kind == Kind::kLoaRate && !(v > 0.0))
          FailInput(name, log.line_of(i), c.name,
                    "ramp rate must be positive, got " + FormatNumber(v));
      }
    }
    if (c.kind == Kind::kVersion || c.kind == Kind::kMass || c.kind == Kind::kFaultCode) {
      // Never excused by --nan-as-fault: what the law was given, not a sensor value.
      for (std::size_t i = 0; i < n; ++i) {
        const double v = (*c.f64)[i];
        if (!std::isfinite(v)) FailInput(name, log.line_of(i), c.name, "non-finite value");
        if (c.kind == Kind::kVersion &&
            !(v >= 1.0 && v <= 9007199254740992.0 && v == std::floor(v)))
          FailInput(name, log.line_of(i), c.name,
                    "a parameter version is an integer >= 1, got " + FormatNumber(v));
        if (c.kind == Kind::kMass && !(v > 20.0 && v < 250.0))
          FailInput(name, log.line_of(i), c.name,
                    "body mass must be in (20, 250) kg, got " + FormatNumber(v));
        if (c.kind == Kind::kFaultCode &&
            !(v == 0.0 || (v >= 1.0 && v < 96.0 && v == std::floor(v) &&
                           controller::IsLatching(
                               static_cast<controller::Fault>(static_cast<std::uint16_t>(v)))))) {
          FailInput(name, log.line_of(i), c.name,
                    "a raised fault is 0 or the number of a latching fault (1-95 but 44, "
                    "controller/fault.hpp), got " +
                        FormatNumber(v));
        }
      }
    }
    if (c.kind != Kind::kSensor || options.nan_as_fault) continue;
    const bool have_valid = c.valid != nullptr && !c.valid->empty();
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isfinite((*c.f64)[i]) || (have_valid && (*c.valid)[i] == 0)) continue;
      FailInput(name, log.line_of(i), c.name,
                "non-finite value " + FormatNumber((*c.f64)[i]) +
                    " (pass --nan-as-fault to replay it as the fault it would be on the device)");
    }
  }

  // --- Time: increasing, at a constant rate ------------------------------------------------
  const auto& t = log.time_s;
  for (std::size_t i = 1; i < n; ++i) {
    if (!(t[i] > t[i - 1])) {
      FailInput(name, log.line_of(i), std::string(col::kTime),
                "time does not increase (" + FormatNumber(t[i]) + " s after " +
                    FormatNumber(t[i - 1]) + " s on line " + std::to_string(log.line_of(i - 1)) +
                    ")");
    }
  }
  // The reference step is the median, so a gap or a change of rate is reported where it
  // happens rather than at the first row.
  log.mean_step_s = (t[n - 1] - t[0]) / static_cast<double>(n - 1);
  Column<double> steps(n - 1);
  for (std::size_t i = 1; i < n; ++i) steps[i - 1] = t[i] - t[i - 1];
  const auto mid = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
  std::nth_element(steps.begin(), mid, steps.end());
  const double typical_s = *mid;
  for (std::size_t i = 1; i < n; ++i) {
    const double step = t[i] - t[i - 1];
    if (std::abs(step - typical_s) > options.rate_tolerance * typical_s) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "varying rate: time step %.6g s differs from the log's typical (median) "
                    "step %.6g s (%.6g Hz) by more than %.3g%%",
                    step, typical_s, 1.0 / typical_s, 100.0 * options.rate_tolerance);
      FailInput(name, log.line_of(i), std::string(col::kTime), buf);
    }
  }
  const double measured_hz = 1.0 / log.mean_step_s;
  if (declared_rate_hz > 0.0) {
    if (std::abs(measured_hz - declared_rate_hz) > options.rate_tolerance * declared_rate_hz) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "the time stamps' rate %.6g Hz contradicts the declared %s",
                    measured_hz, ("rate_hz=" + FormatNumber(declared_rate_hz)).c_str());
      FailInput(name, 0, std::string(col::kTime), buf);
    }
    log.rate_hz = declared_rate_hz;
    log.rate_declared = true;
  } else if (std::abs(measured_hz - std::round(measured_hz)) <= 1e-3 * measured_hz) {
    log.rate_hz = std::round(measured_hz);
  } else {
    log.rate_hz = std::round(1000.0 * measured_hz) / 1000.0;
  }

  // Detector channels not given (heel strikes are): constants the detector never sees.
  for (std::size_t s = 0; s < 2; ++s) {
    if (log.accel_normal_mps2[s].empty()) log.accel_normal_mps2[s].assign(n, 0.0);
  }
  if (log.accel_vertical_torso_mps2.empty()) log.accel_vertical_torso_mps2.assign(n, 9.81);
  return log;
}

InputLog ReadInputLog(const std::string& path, const ReadOptions& options) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path + ": cannot open: " + std::strerror(errno), 0, "");
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
    // A regular file is mapped, not copied: no fresh pages to touch for the text.
    const auto size = static_cast<std::size_t>(st.st_size);
    void* m = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
    ::close(fd);
    if (m == MAP_FAILED) throw InputError(path + ": cannot map: " + std::strerror(errno), 0, "");
    ::madvise(m, size, MADV_SEQUENTIAL);
    struct Unmap {
      void* p;
      std::size_t n;
      ~Unmap() { ::munmap(p, n); }
    } unmap{m, size};
    return ParseInputLog(std::string_view(static_cast<const char*>(m), size), path, options);
  }
  // Anything else (a pipe, an empty file): read it.
  std::string text;
  char buf[1 << 16];
  for (;;) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      const int e = errno;
      ::close(fd);
      throw InputError(path + ": read error: " + std::strerror(e), 0, "");
    }
    if (got == 0) break;
    text.append(buf, static_cast<std::size_t>(got));
  }
  ::close(fd);
  return ParseInputLog(text, path, options);
}

void FailInput(std::string_view name, std::size_t line, const std::string& column,
               const std::string& what) {
  std::string msg(name);
  if (line > 0) msg += " line " + std::to_string(line);
  if (!column.empty()) msg += ", column '" + column + "'";
  msg += ": " + what;
  throw InputError(msg, line, column);
}

}  // namespace exotune::replay
