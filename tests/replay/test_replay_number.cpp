// The replay's fast number text against the standard library it replaces: the same bytes
// as std::to_chars for every double, the same value as std::from_chars for every text.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>

#include "replay_number.hpp"
#include "replay_run.hpp"

namespace exotune::replay {
namespace {

std::string Std(double v) {
  char buf[64];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

std::string Fast(double v) {
  char buf[64];
  return std::string(buf, ShortestChars(buf, v));
}

// Random doubles, a third anywhere, the rest where a replay's values are (1e-22 to 2^53),
// with the irregular spacing at powers of two (mantissa 0) over-represented.
double RandomDouble(std::mt19937_64& g, int mode) {
  std::uint64_t bits = g();
  if (mode == 1) {
    bits = (bits & 0x800F'FFFF'FFFF'FFFFULL) | (std::uint64_t{950 + g() % 125} << 52);
    if (g() % 8 == 0) bits &= ~0x000F'FFFF'FFFF'FFFFULL;
  } else if (mode == 2) {  // short mantissas: whole numbers and short decimals
    bits = (bits & 0x8000'0000'0000'0000ULL) | (std::uint64_t{950 + g() % 125} << 52) | (g() % 64);
  }
  return std::bit_cast<double>(bits);
}

TEST(ReplayNumber, ShortestCharsWritesTheBytesOfToCharsForRandomDoubles) {
  std::mt19937_64 g(20261213);
  int mismatches = 0;
  for (int i = 0; i < 1'500'000; ++i) {
    const double v = RandomDouble(g, i % 3);
    if (Std(v) != Fast(v) && ++mismatches <= 5) ADD_FAILURE() << Std(v) << " vs " << Fast(v);
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(ReplayNumber, ShortestCharsWritesTheBytesOfToCharsAtEdges) {
  for (double v : {0.0,
                   -0.0,
                   1.0,
                   -1.0,
                   0.5,
                   1e5,
                   1e6,
                   123456.0,
                   1e-5,
                   1e-4,
                   4e-4,
                   0.1,
                   0.3,
                   0.15000000000000002,
                   1e15,
                   1e16,
                   9007199254740991.0,
                   9007199254740992.0,
                   4503599627370496.5,
                   1e-21,
                   1e-22,
                   2.2250738585072014e-308,
                   5e-324,
                   1e300,
                   1e22,
                   1e23,
                   std::nan(""),
                   -std::nan(""),
                   HUGE_VAL,
                   -HUGE_VAL}) {
    EXPECT_EQ(Fast(v), Std(v));
  }
  for (int q = -1074; q < 1024; ++q) {  // powers of two and their neighbours
    const double v = std::ldexp(1.0, q);
    for (double x : {v, std::nextafter(v, 0.0), std::nextafter(v, HUGE_VAL)}) {
      EXPECT_EQ(Fast(x), Std(x));
      EXPECT_EQ(Fast(-x), Std(-x));
    }
  }
  for (int e = -330; e <= 308; ++e) {  // powers of ten and their neighbours
    const double v = std::pow(10.0, e);
    for (double x : {v, std::nextafter(v, 0.0), std::nextafter(v, HUGE_VAL), 3 * v, 7 * v}) {
      EXPECT_EQ(Fast(x), Std(x));
    }
  }
}

TEST(ReplayNumber, WriteExactAppendsACommaAfterTheShortestText) {
  char buf[64];
  char* end = WriteExact(buf, 0.15000000000000002);
  EXPECT_EQ(std::string(buf, end), "0.15000000000000002,");
  end = WriteExact(buf, 4e-4);
  EXPECT_EQ(std::string(buf, end), "4e-04,");
}

void ExpectParsesLikeFromChars(const std::string& s) {
  double want = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), want);
  double got = 0.0;
  if (!ParseDecimal(s.data(), s.data() + s.size(), &got)) return;  // left to from_chars
  ASSERT_EQ(r.ec, std::errc()) << s;
  ASSERT_EQ(r.ptr, s.data() + s.size()) << s;
  EXPECT_EQ(std::bit_cast<std::uint64_t>(got), std::bit_cast<std::uint64_t>(want)) << s;
}

TEST(ReplayNumber, ParseDecimalReadsWhatFromCharsReads) {
  std::mt19937_64 g(8);
  char buf[64];
  for (int i = 0; i < 300'000; ++i) {
    const auto m = static_cast<long long>(g() % 2'000'000'000'000ULL) - 1'000'000'000'000LL;
    const int decimals = static_cast<int>(g() % 12);
    const double scale = std::pow(10.0, -static_cast<int>(g() % 8));
    int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, static_cast<double>(m) * scale);
    ExpectParsesLikeFromChars(std::string(buf, static_cast<std::size_t>(n)));
    n = std::snprintf(buf, sizeof buf, "%llde%d", m % 100000, static_cast<int>(g() % 50) - 25);
    ExpectParsesLikeFromChars(std::string(buf, static_cast<std::size_t>(n)));
    ExpectParsesLikeFromChars(Std(RandomDouble(g, i % 3)));
  }
  for (const char* s :
       {"0", "-0", "0.000", "-0.0", "1", "9.81", "-1e-3", "1E+05", "123456789012345",
        "0.1234567890123456789", "1234567890123456789", "1e22", "1e23", "1e-22"}) {
    ExpectParsesLikeFromChars(s);
  }
}

TEST(ReplayNumber, ParseDecimalLeavesOddFormsToFromChars) {
  double v = 0.0;
  for (const char* s : {"", "-", ".5", "5.", "1e", "1e+", "nan", "inf", "1e999", "0x10", "1,2",
                        "1.2.3", "--1", "1234567890123456789", "1e-400"}) {
    EXPECT_FALSE(ParseDecimal(s, s + std::char_traits<char>::length(s), &v)) << s;
  }
}

}  // namespace
}  // namespace exotune::replay
