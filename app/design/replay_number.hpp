// Fast number text for the replay's CSV files, byte-identical to the standard library's.
//
// The replay writes ~50 doubles a tick in the shortest form that reads back to the same
// double (REPLAY.md). std::to_chars (libstdc++'s Ryu) costs 35-50 ns a number on our
// 2-CPU build machine (measured 2026-12-13), which capped the end-to-end replay at about
// 0.5 M ticks/s. ShortestChars does the same job with exact integer arithmetic for the
// values a replay produces (|v| from ~1e-21 to 2^53), the Schubfach algorithm (R.
// Giulietti, "The Schubfach way to render doubles", 2020) with an exact power of ten in
// place of its 126-bit approximation, and hands every other value (0 excepted, non-finite,
// subnormal, tiny or huge) to std::to_chars. The bytes are the same as std::to_chars's
// either way: the same shortest digits, closest to the value, and the same choice of
// fixed or scientific form (the shorter, fixed on a tie). tests/replay proves it on
// millions of values.
//
// ParseDecimal is the matching fast path for reading: a plain decimal with at most 15
// significant digits and a small exponent is converted exactly (Clinger's fast path:
// an integer below 2^53 times or divided by an exact power of ten is one correctly
// rounded operation); anything else is left to std::from_chars.
//
// @note no allocation, no exceptions, thread-safe (no state).
#pragma once

#include <cstddef>

namespace exotune::replay {

// Longest text ShortestChars writes ("-2.2250738585072014e-308").
inline constexpr std::size_t kMaxShortestChars = 24;
// Room ShortestChars needs at p: it stores a fixed-size block (faster than copying exactly
// the text's length), of which the bytes past the returned end are scratch.
inline constexpr std::size_t kShortestRoom = 32;

// Writes the shortest round-trip text of v at p (kShortestRoom bytes of room), exactly as
// std::to_chars(p, p + kMaxShortestChars, v) does; returns the end of the text.
char* ShortestChars(char* p, double v) noexcept;

// Parses [b, e) as std::from_chars(b, e, *out) does (general format). Returns true and
// sets *out when the whole range is a number; false when it is not, or does not fit.
bool ParseDecimal(const char* b, const char* e, double* out) noexcept;

}  // namespace exotune::replay
