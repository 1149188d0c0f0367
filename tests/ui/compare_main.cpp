// exotune_ui_compare GOLDEN ACTUAL DIFF_OUT [CHANNEL_TOL] [MAX_FRACTION]
// Exit 0 when ACTUAL matches GOLDEN within the tolerance; otherwise write DIFF_OUT
// (differing pixels red over a faded golden), say by how much, exit 1.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "image.hpp"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s GOLDEN ACTUAL DIFF_OUT [CHANNEL_TOL] [MAX_FRACTION]\n",
                 argv[0]);
    return 2;
  }
  const int tol = argc > 4 ? std::atoi(argv[4]) : 16;
  const double max_fraction = argc > 5 ? std::atof(argv[5]) : 0.001;
  exotune::ui::RgbImage golden, actual;
  if (auto e = exotune::ui::ReadPng(argv[1], &golden); !e.empty()) {
    std::fprintf(stderr, "%s\n", e.c_str());
    return 1;
  }
  if (auto e = exotune::ui::ReadPng(argv[2], &actual); !e.empty()) {
    std::fprintf(stderr, "%s\n", e.c_str());
    return 1;
  }
  const auto d = exotune::ui::CompareImages(golden, actual, tol);
  if (!d.same_size) {
    std::fprintf(stderr, "size differs: golden %dx%d, actual %dx%d\n", golden.width, golden.height,
                 actual.width, actual.height);
    return 1;
  }
  std::printf("%s: %lld pixels differ (%.4f %%), largest channel difference %d\n", argv[2],
              static_cast<long long>(d.differing), d.fraction * 100.0, d.max_delta);
  if (d.fraction <= max_fraction) return 0;
  exotune::ui::WritePng(argv[3], d.diff);
  std::fprintf(stderr, "differs beyond tolerance (%d levels, %.3f %% of pixels): diff in %s\n", tol,
               max_fraction * 100.0, argv[3]);
  return 1;
}
