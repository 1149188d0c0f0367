#include "replay_run.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "replay_number.hpp"

namespace exotune::replay {
namespace ctl = exotune::controller;

Replay::Replay(const InputLog& log, const ctl::ParamSet& params, const RunOptions& options)
    : log_(&log),
      controller_(log.rate_hz, params),
      dt_s_(1.0 / log.rate_hz),
      fade_(params),
      changes_(options.param_changes),
      changes_size_(options.param_changes ? options.param_changes->size() : 0) {
  const auto v = ctl::ValidateSet(params);
  if (!v.ok()) {
    throw std::invalid_argument("parameter '" + std::string(ctl::Spec(v.id).name) + "' is " +
                                std::string(ctl::ToString(v.error)));
  }
  // The log's mass when it has one (the reader checked it), else the option's.
  const double mass_kg = log.has_mass() ? log.mass_kg[0] : options.mass_kg;
  if (!controller_.SetBodyMass(mass_kg)) {
    throw std::invalid_argument("body mass " + std::to_string(mass_kg) +
                                " kg refused by the controller (allowed: 20 to 250 kg)");
  }
  for (std::size_t k = 1; k < changes_size_; ++k) {
    if ((*changes_)[k].row <= (*changes_)[k - 1].row)
      throw std::invalid_argument("parameter changes out of row order");
  }
  if (!(options.loa >= 0.0 && options.loa <= 1.0)) {
    throw std::invalid_argument("level of assistance " + std::to_string(options.loa) +
                                " is outside [0, 1]");
  }
  // The log's first request when it carries them (Step(0) repeats it: the same state),
  // else --loa at the fastest rate the profile allows.
  const auto req = log.has_loa()
                       ? controller_.RequestLoa(log.loa_target[0], log.loa_rate_per_s[0])
                       : controller_.RequestLoa(options.loa, params[ctl::ParamId::kOutLoaRateMax]);
  if (!options.settle) return;

  // Hold the first row while the level ramps up, then 1 s more for the filters.
  const double ramp_s = req.target / req.rate_per_s;
  settle_ticks_ = static_cast<std::size_t>(std::ceil((ramp_s + 1.0) / dt_s_));
  const auto dt_us = static_cast<std::uint64_t>(std::llround(dt_s_ * 1e6));
  for (std::size_t k = 0; k < settle_ticks_; ++k) {
    Fill(0, k * dt_us);
    for (auto& hs : in_.heel_strike) hs = hs >= 0 ? 0 : hs;  // no strikes while held
    controller_.Tick(in_, dt_s_);
  }
  settle_span_us_ = settle_ticks_ * dt_us;
}

std::vector<std::string> OutputColumnNames() {
  std::vector<std::string> names = {"time_s"};
  VisitOutputColumns(ctl::ControllerOutput{},
                     [&](const char* base, int side, const char* unit, const auto&) {
                       std::string n = base;
                       if (side >= 0) n += side == 0 ? "_l" : "_r";
                       n += unit;
                       names.push_back(std::move(n));
                     });
  return names;
}

CsvWriter::CsvWriter(const std::string& path) : path_(path), buf_(1 << 20) {
  f_ = std::fopen(path.c_str(), "wb");
  if (f_ == nullptr) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));
  p_ = buf_.data();
  end_ = buf_.data() + buf_.size();
}

CsvWriter::~CsvWriter() {
  if (f_ != nullptr) std::fclose(f_);
}

void CsvWriter::Header(const std::vector<std::string>& names) {
  for (const auto& n : names) {
    Reserve(n.size() + 1);
    std::memcpy(p_, n.data(), n.size());
    p_ += n.size();
    *p_++ = ',';
  }
  EndRow();
}

NumberFormat NumberFormat::Decimals(int n) {
  NumberFormat f;
  if (n < 0) return f;
  f.decimals = n > 12 ? 12 : n;
  for (int i = 0; i < f.decimals; ++i) f.unit *= 10;
  f.scale = static_cast<double>(f.unit);
  return f;
}

char* WriteExact(char* p, double v) noexcept {
  p = ShortestChars(p, v);  // the bytes of std::to_chars, faster (replay_number.hpp)
  *p++ = ',';
  return p;
}

char* WriteFixed(char* p, double v, const NumberFormat& f) noexcept {
  const double scaled = v * f.scale;
  if (!(scaled > -9e18 && scaled < 9e18)) {  // huge or non-finite
    p = std::to_chars(p, p + kMaxNumberChars, v, std::chars_format::general, 17).ptr;
    *p++ = ',';
    return p;
  }
  auto x = static_cast<std::int64_t>(scaled < 0.0 ? scaled - 0.5 : scaled + 0.5);
  if (x < 0) {
    *p++ = '-';
    x = -x;
  }
  // All digits of round(|v| * 10^d), two at a time from the end (constant divisors only),
  // then the point is placed d digits from the right and trailing zeros are dropped.
  static constexpr char kPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";
  char tmp[32];
  char* const e = tmp + sizeof tmp;
  char* q = e;
  auto ux = static_cast<std::uint64_t>(x);
  while (ux >= 100) {
    const auto r = static_cast<unsigned>(ux % 100);
    ux /= 100;
    q -= 2;
    std::memcpy(q, kPairs + 2 * r, 2);
  }
  if (ux >= 10) {
    q -= 2;
    std::memcpy(q, kPairs + 2 * ux, 2);
  } else {
    *--q = static_cast<char>('0' + ux);
  }
  const auto len = static_cast<int>(e - q);
  const int d = f.decimals;
  const char* frac = e - d;  // the fraction's digits, possibly with leading zeros to add
  if (len > d) {
    const auto int_len = static_cast<std::size_t>(len - d);
    std::memcpy(p, q, int_len);
    p += int_len;
  } else {
    *p++ = '0';
  }
  const char* frac_end = e;
  while (frac_end > frac && frac_end > q && frac_end[-1] == '0') --frac_end;
  if (frac_end > frac && frac_end > q) {
    *p++ = '.';
    for (int z = len; z < d; ++z) *p++ = '0';  // leading zeros of a small fraction
    const char* from = std::max(frac, static_cast<const char*>(q));
    const auto n = static_cast<std::size_t>(frac_end - from);
    std::memcpy(p, from, n);
    p += n;
  }
  *p++ = ',';
  return p;
}

char* WriteInteger(char* p, std::uint32_t v) noexcept {
  p = std::to_chars(p, p + kMaxNumberChars, v).ptr;
  *p++ = ',';
  return p;
}

void CsvWriter::Write(const char* data, std::size_t n) {
  Flush();
  if (n > 0 && std::fwrite(data, 1, n, f_) != n) {
    throw std::runtime_error(path_ + ": write error: " + std::strerror(errno));
  }
}

void CsvWriter::Flush() {
  const auto n = static_cast<std::size_t>(p_ - buf_.data());
  if (n > 0 && std::fwrite(buf_.data(), 1, n, f_) != n) {
    throw std::runtime_error(path_ + ": write error: " + std::strerror(errno));
  }
  p_ = buf_.data();
}

void CsvWriter::Close() {
  Flush();
  const int rc = std::fclose(f_);
  f_ = nullptr;
  if (rc != 0) throw std::runtime_error(path_ + ": write error: " + std::strerror(errno));
}

namespace {
// For each number column (in visiting order), an earlier one of the same row that often
// holds the very same double (-1: none): tau_cmd is tau_filtered unless the clamp or the
// slew limit acts, tau_gait_mod is tau_gait without attenuation, and both sides'
// eta_sts_torso come from the one torso. On the benchmark's walking log these are 10 %
// of the numbers that differ from the row before (0.51 M of 4.8 M).
const std::array<std::int8_t, 64>& RowAliases() {
  static const std::array<std::int8_t, 64> table = [] {
    std::array<std::int8_t, 64> t{};
    t.fill(-1);
    std::vector<std::string> names;  // the number columns, as RowVisitor counts them
    VisitOutputColumns(
        ctl::ControllerOutput{}, [&](const char* base, int side, const char*, const auto& v) {
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, double>)
            names.push_back(std::string(base) + (side < 0 ? "" : side == 0 ? "_l" : "_r"));
        });
    auto at = [&](const std::string& n) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
    };
    auto alias = [&](const std::string& col, const std::string& earlier) {
      if (at(col) < t.size() && at(earlier) < at(col))
        t[at(col)] = static_cast<std::int8_t>(at(earlier));
    };
    for (const std::string s : {"_l", "_r"}) {
      alias("tau_cmd" + s, "tau_filtered" + s);
      alias("tau_gait_mod" + s, "tau_gait" + s);
    }
    alias("eta_sts_torso_r", "eta_sts_torso_l");
    return t;
  }();
  return table;
}

// Writes one row's values. A number equal (bit for bit) to the same column's in the row
// before is copied from that row's text instead of formatted again (constants, held
// values, saturated sigmoids: over a third of the numbers of a walking log), and one equal
// to its alias column's in this row (RowAliases) from that text.
struct RowVisitor {
  char** p;
  const NumberFormat* f;
  OutputRowCache* cache;
  const std::array<std::int8_t, 64>& aliases = RowAliases();
  std::size_t column = 0;
  void operator()(const char*, int, const char*, double v) {
    if (cache == nullptr) {
      *p = WriteNumber(*p, v, *f);
      return;
    }
    const std::int8_t alias = aliases[column];
    auto& c = cache->numbers[column++];
    const auto bits = std::bit_cast<std::uint64_t>(v);
    char* const at = *p;
    if (c.text != nullptr && c.bits == bits) {
      std::memcpy(at, c.text, kShortestRoom);  // c.text is a row back: no overlap
      *p = at + c.len;
    } else if (const auto& a = cache->numbers[static_cast<std::size_t>(alias < 0 ? 0 : alias)];
               alias >= 0 && a.bits == bits && a.text != nullptr) {
      std::memcpy(at, a.text, a.len);  // this row's, just before: exactly its length
      *p = at + a.len;
    } else {
      *p = WriteNumber(at, v, *f);
    }
    c = {bits, at, static_cast<std::uint32_t>(*p - at)};
  }
  void operator()(const char*, int, const char*, bool v) { *p = WriteBit(*p, v); }
  void operator()(const char*, int, const char*, ctl::Fault v) {
    *p = WriteInteger(*p, static_cast<std::uint32_t>(v));
  }
};
}  // namespace

char* FormatOutputRow(char* p, double time_s, const ctl::ControllerOutput& o, const NumberFormat& f,
                      OutputRowCache* cache) noexcept {
  p = WriteExact(p, time_s);
  VisitOutputColumns(o, RowVisitor{&p, &f, cache});
  p[-1] = '\n';
  return p;
}

}  // namespace exotune::replay
