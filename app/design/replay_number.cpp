#include "replay_number.hpp"

#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>

namespace exotune::replay {
namespace {

__extension__ using U128 = unsigned __int128;

// g = 10^r * 2^(125 - floor(log2(10^r))) for r = 0..37, split as g1 * 2^63 + g0: the
// exact power of ten, normalised to [2^125, 2^126). (Schubfach rounds 10^r up to 126 bits
// for every r; these are exact, so every comparison below is exact, not only proven so.)
constexpr int kMaxPow10 = 37;
struct Pow10 {
  std::uint64_t g1, g0;
  int log2;  // floor(log2(10^r))
};
constexpr std::array<Pow10, kMaxPow10 + 1> kPow10 = [] {
  std::array<Pow10, kMaxPow10 + 1> t{};
  U128 p = 1;
  for (std::size_t r = 0; r <= kMaxPow10; ++r, p *= 10) {
    int log2 = 0;
    while ((p >> (log2 + 1)) != 0) ++log2;
    const U128 g = p << (125 - log2);
    t[r] = {static_cast<std::uint64_t>(g >> 63),
            static_cast<std::uint64_t>(g) & ((std::uint64_t{1} << 63) - 1), log2};
  }
  return t;
}();

constexpr std::uint64_t kHidden = std::uint64_t{1} << 52;

// floor(log10(2^q)) and floor(log10(3/4 2^q)), exact for |q| <= 1700 (checked in the
// tests over the range used here).
constexpr int FloorLog10Pow2(int q) {
  return static_cast<int>((static_cast<std::int64_t>(q) * 661971961083LL) >> 41);
}
constexpr int FloorLog10ThreeQuartersPow2(int q) {
  return static_cast<int>((static_cast<std::int64_t>(q) * 661971961083LL - 274743187321LL) >> 41);
}

// Round to odd of g * cp / 2^127: the integer part with its lowest bit set when any
// fraction was dropped, so comparing it with an even integer (or, strictly, with an odd
// one) gives the exact answer. cp < 2^60. Fixed shifts only: no branches.
inline std::uint64_t RoundToOdd(const Pow10& g, std::uint64_t cp) noexcept {
  const U128 x = static_cast<U128>(g.g0) * cp;  // x1 * 2^64 + x0
  const U128 y = static_cast<U128>(g.g1) * cp;  // y1 * 2^64 + y0
  const auto x0 = static_cast<std::uint64_t>(x);
  const auto x1 = static_cast<std::uint64_t>(x >> 64);
  const auto y0 = static_cast<std::uint64_t>(y);
  const auto y1 = static_cast<std::uint64_t>(y >> 64);
  // g cp / 2^127 = y1 + ((y0 >> 1) + x1) / 2^63 + (y0 & 1) / 2^64 + x0 / 2^127
  const std::uint64_t z = (y0 >> 1) + x1;
  const std::uint64_t dropped = (z << 1) | (y0 & 1) | x0;
  return (y1 + (z >> 63)) | static_cast<std::uint64_t>(dropped != 0);
}

// The shortest decimal d * 10^k in the rounding interval of v = c * 2^q (c normal,
// q <= 0), closest to v on a tie of length (even d on an exact tie). False when the
// power of ten needed is beyond the table (|v| below ~1e-21).
inline bool ShortestDecimal(std::uint64_t c, int q, std::uint64_t* d, int* k) noexcept {
  const std::uint64_t out = c & 1;  // an odd c: the interval's ends are excluded
  const std::uint64_t cb = c << 2;
  const std::uint64_t cbr = cb + 2;
  std::uint64_t cbl;
  int kk;
  if (c != kHidden) {
    cbl = cb - 2;
    kk = FloorLog10Pow2(q);
  } else {  // the lower neighbour is closer
    cbl = cb - 1;
    kk = FloorLog10ThreeQuartersPow2(q);
  }
  if (-kk > kMaxPow10) return false;
  // vb, vbl, vbr: 4 v, 4 (lower end), 4 (upper end), each / 10^k, rounded to odd:
  // x 2^q / 10^k = x 2^h g / 2^127 with h = q + log2(10^-k) + 2, in [2, 5].
  const Pow10& g = kPow10[static_cast<std::size_t>(-kk)];
  const int h = q + g.log2 + 2;
  const std::uint64_t vb = RoundToOdd(g, cb << h);
  const std::uint64_t vbl = RoundToOdd(g, cbl << h);
  const std::uint64_t vbr = RoundToOdd(g, cbr << h);
  const std::uint64_t s = vb >> 2;
  if (s >= 100) {  // one digit fewer: a multiple of 10^(k+1) in the interval
    const std::uint64_t sp10 = 10 * (s / 10);
    const std::uint64_t tp10 = sp10 + 10;
    const bool upin = vbl + out <= sp10 << 2;
    const bool wpin = (tp10 << 2) + out <= vbr;
    if (upin != wpin) {
      *d = upin ? sp10 : tp10;
      *k = kk;
      return true;
    }
  }
  const std::uint64_t t = s + 1;
  const bool uin = vbl + out <= s << 2;
  const bool win = (t << 2) + out <= vbr;
  if (uin != win) {
    *d = uin ? s : t;
  } else {  // both in the interval: the closer one, the even one on an exact tie
    const auto cmp = static_cast<std::int64_t>(vb - ((s + t) << 1));
    *d = cmp < 0 || (cmp == 0 && (s & 1) == 0) ? s : t;
  }
  *k = kk;
  return true;
}

constexpr char kPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

inline void Pair(char* q, unsigned v) noexcept { std::memcpy(q, kPairs + 2 * v, 2); }

// Digits of d, right-aligned ending at `end`; returns the first. Eight digits at a time
// from the end, each eight in two independent halves (short dependency chains).
inline char* Digits(std::uint64_t d, char* end) noexcept {
  char* q = end;
  while (d >= 100000000) {
    const auto lo = static_cast<std::uint32_t>(d % 100000000);
    d /= 100000000;
    q -= 8;
    const std::uint32_t a = lo / 10000;
    const std::uint32_t b = lo % 10000;
    Pair(q, a / 100);
    Pair(q + 2, a % 100);
    Pair(q + 4, b / 100);
    Pair(q + 6, b % 100);
  }
  auto x = static_cast<std::uint32_t>(d);
  while (x >= 100) {
    q -= 2;
    Pair(q, x % 100);
    x /= 100;
  }
  if (x >= 10) {
    q -= 2;
    Pair(q, x);
  } else {
    *--q = static_cast<char>('0' + x);
  }
  return q;
}

// Number of decimal digits of d > 0.
inline int DecimalLength(std::uint64_t d) noexcept {
  static constexpr std::uint64_t kP[] = {1,
                                         10,
                                         100,
                                         1000,
                                         10000,
                                         100000,
                                         1000000,
                                         10000000,
                                         100000000,
                                         1000000000,
                                         10000000000,
                                         100000000000,
                                         1000000000000,
                                         10000000000000,
                                         100000000000000,
                                         1000000000000000,
                                         10000000000000000,
                                         100000000000000000,
                                         1000000000000000000,
                                         10000000000000000000u};
  const int t =
      (static_cast<int>(std::bit_width(d)) * 1233) >> 12;  // floor(log10(2^bits)), or one more
  return t - static_cast<int>(d < kP[t]) + 1;
}

}  // namespace

char* ShortestChars(char* p, double v) noexcept {
  const auto bits = std::bit_cast<std::uint64_t>(v);
  const auto biased = static_cast<int>((bits >> 52) & 0x7FF);
  const std::uint64_t frac = bits & (kHidden - 1);
  const bool neg = (bits >> 63) != 0;
  if (biased == 0 && frac == 0) {  // +-0
    if (neg) *p++ = '-';
    *p++ = '0';
    return p;
  }
  const int q = biased - 1075;  // v = c * 2^q
  if (biased == 0 || biased == 0x7FF || q > 0) {
    return std::to_chars(p, p + kMaxShortestChars, v).ptr;  // subnormal, non-finite, >= 2^53
  }
  const std::uint64_t c = kHidden | frac;
  std::uint64_t d;
  int k;
  if (q > -53 && ((c >> -q) << -q) == c) {  // an integer below 2^53
    d = c >> -q;
    k = 0;
  } else if (!ShortestDecimal(c, q, &d, &k)) {
    return std::to_chars(p, p + kMaxShortestChars, v).ptr;  // tiny
  }
  while (d % 10 == 0) {
    d /= 10;
    ++k;
  }
  // Written in place, digits straight to their final position (a text composed
  // elsewhere and copied would stall on store forwarding, ~15 cycles a copy).
  const int n = DecimalLength(d);
  const int e10 = n - 1 + k;  // exponent of the scientific form
  const int sci_len = n + (n > 1 ? 1 : 0) + 2 + (e10 >= 100 || e10 <= -100 ? 3 : 2);
  const int fixed_len = k >= 0 ? n + k : (e10 >= 0 ? n + 1 : n + 1 - e10);
  if (neg) *p++ = '-';
  if (fixed_len <= sci_len) {
    if (k >= 0) {  // a whole number: its digits, then zeros (exact: |v| < 2^53)
      Digits(d, p + n);
      std::memset(p + n, '0', 15);  // k <= 15: n + k <= 16
      return p + n + k;
    }
    if (e10 >= 0) {  // ddd.ddd: digits one place right, then the whole part moved back
      Digits(d, p + n + 1);
      for (int i = 0; i <= e10; ++i) p[i] = p[i + 1];
      p[e10 + 1] = '.';
      return p + n + 1;
    }
    std::memcpy(p, "0.000000000000000000000000", 24);  // 0.000ddd
    p += 1 - e10;
    Digits(d, p + n);
    return p + n;
  }
  Digits(d, p + n + 1);  // d.ddde-xx: digits one place right, the first moved back
  p[0] = p[1];
  p[1] = '.';
  p += n > 1 ? n + 1 : 1;
  *p++ = 'e';
  int e = e10;
  *p++ = e < 0 ? '-' : '+';
  e = e < 0 ? -e : e;
  if (e >= 100) {
    *p++ = static_cast<char>('0' + e / 100);
    e %= 100;
  }
  Pair(p, static_cast<unsigned>(e));
  return p + 2;
}

bool ParseDecimal(const char* b, const char* e, double* out) noexcept {
  static constexpr double kExact[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const char* p = b;
  const bool neg = p < e && *p == '-';
  if (neg) ++p;
  std::uint64_t m = 0;
  int significant = 0;  // digits of m, leading zeros excluded
  int exp10 = 0;
  auto digit = [&](bool fraction) {
    const auto dg = static_cast<unsigned>(*p - '0');
    if (m != 0 || dg != 0) ++significant;
    m = m * 10 + dg;
    if (fraction) --exp10;
    ++p;
  };
  const char* const int_start = p;
  while (p < e && *p >= '0' && *p <= '9' && significant <= 15) digit(false);
  if (p == int_start) return false;  // ".5", "-", "nan", "inf": std::from_chars decides
  if (p < e && *p == '.') {
    ++p;
    const char* const frac_start = p;
    while (p < e && *p >= '0' && *p <= '9' && significant <= 15) digit(true);
    if (p == frac_start) return false;
  }
  if (p < e && (*p == 'e' || *p == 'E')) {
    ++p;
    const bool eneg = p < e && *p == '-';
    if (p < e && (*p == '-' || *p == '+')) ++p;
    const char* const exp_start = p;
    int x = 0;
    while (p < e && *p >= '0' && *p <= '9' && p - exp_start < 4) x = x * 10 + (*p++ - '0');
    if (p == exp_start) return false;
    exp10 += eneg ? -x : x;
  }
  // Anything left (more than 15 significant digits included): not for the fast path.
  if (p != e || significant > 15) return false;
  if (exp10 < -22 || exp10 > 22) return false;
  double x = static_cast<double>(m);  // exact: m < 10^15 < 2^53
  x = exp10 < 0 ? x / kExact[-exp10] : x * kExact[exp10];
  *out = neg ? -x : x;
  return true;
}

}  // namespace exotune::replay
