// Small helpers shared by the tools: strict number parsing and CLI11 error handling.
#pragma once

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace exotune::controller_cli {

// Whole-string double parse. false with a reason for junk, overflow or non-finite.
inline bool ParseFinite(const std::string& s, double* out, std::string* why) {
  if (s.empty()) {
    *why = "empty number";
    return false;
  }
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') {
    *why = "'" + s + "' is not a number";
    return false;
  }
  if (!std::isfinite(v) || errno == ERANGE) {
    *why = "'" + s + "' is not a finite number";
    return false;
  }
  *out = v;
  return true;
}

// Whole-string integer parse, decimal or 0x-hex.
inline bool ParseInt(const std::string& s, long* out, std::string* why) {
  errno = 0;
  char* end = nullptr;
  const bool hex = s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X');
  const long v = std::strtol(s.c_str(), &end, hex ? 16 : 10);
  if (s.empty() || end == s.c_str() || *end != '\0' || errno == ERANGE) {
    *why = "'" + s + "' is not an integer";
    return false;
  }
  *out = v;
  return true;
}

// CLI11's Range lets NaN through (every comparison with it is false): every floating
// option of the daemon and sim-rig checks this first, so "--loa nan" is bad usage (2).
inline const CLI::Validator kFinite(
    [](std::string& s) -> std::string {
      double v = 0.0;
      std::string why;
      return ParseFinite(s, &v, &why) ? std::string() : why;
    },
    "FINITE");

// Runs app.parse; returns -1 to go on, else the exit status (0 for --help, 2 for errors).
inline int ParseOrExit(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s\n", app.get_name().c_str(), e.what());
    return 2;
  }
  return -1;
}

}  // namespace exotune::controller_cli
