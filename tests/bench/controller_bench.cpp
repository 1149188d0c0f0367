// One bilateral tick of the law (Google Benchmark), and the allocations it makes.
// With --figures, prints `controller.tick_ns` (the median of BM_BilateralTick's nine
// repetitions) and `controller.allocations_per_tick` lines after the benchmark table.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exotune/controller/controller.hpp>
#include <new>
#include <vector>

namespace {
std::atomic<long> g_allocations{0};
}
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace ctl = exotune::controller;

namespace {
// A walking-like input stream: thighs in antiphase, heel-strike spikes once a stride.
std::vector<ctl::ControllerInput> MakeStream() {
  std::vector<ctl::ControllerInput> v(275 * 4);
  for (std::size_t k = 0; k < v.size(); ++k) {
    const double ph = 2.0 * M_PI * double(k) / 275.0;
    auto& in = v[k];
    for (int s = 0; s < 2; ++s) {
      in.thigh[s].valid = true;
      in.thigh[s].angle_rad = (s == 0 ? 1.0 : -1.0) * 0.35 * std::sin(ph) + 0.05;
      in.thigh[s].accel_normal_mps2 = (k % 275 == (s == 0 ? 0u : 137u)) ? 40.0 : 1.0;
    }
    in.torso.valid = true;
    in.torso.angle_rad = 0.15;
    in.heel_strike = {-1, -1};
  }
  return v;
}

void BM_BilateralTick(benchmark::State& state) {
  ctl::ParamSet p = ctl::ParamSet::Defaults();
  p[ctl::ParamId::kOutLoaRateMax] = 1.0;
  ctl::Controller c(250.0, p);
  c.SetBodyMass(70.0);
  c.RequestLoa(0.5, 1.0);
  auto stream = MakeStream();
  std::uint64_t k = 0;
  for (auto _ : state) {
    auto& in = stream[k % stream.size()];
    const std::uint64_t t = 1000000 + k * 4000;
    in.t_us = in.thigh[0].t_sample_us = in.thigh[1].t_sample_us = in.torso.t_sample_us = t;
    benchmark::DoNotOptimize(c.Tick(in, 0.004));
    ++k;
  }
}
BENCHMARK(BM_BilateralTick)->Repetitions(9)->ReportAggregatesOnly(true);

// Keeps the median aggregate of BM_BilateralTick (9 repetitions) for the figure while
// the console reporter prints the usual table.
class FigureReporter : public benchmark::ConsoleReporter {
 public:
  FigureReporter() : ConsoleReporter(isatty(fileno(stdout)) ? OO_ColorTabular : OO_Tabular) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median" &&
          r.benchmark_name().rfind("BM_BilateralTick", 0) == 0)
        median_ns = r.GetAdjustedRealTime();  // the benchmark's time unit is ns
    }
    ConsoleReporter::ReportRuns(runs);
  }
  double median_ns = std::nan("");
};

double AllocationsPerTick() {
  ctl::Controller c(250.0);
  c.SetBodyMass(70.0);
  c.RequestLoa(0.5, 0.1);
  auto stream = MakeStream();
  const long before = g_allocations.load();
  for (std::uint64_t k = 0; k < 100000; ++k) {
    auto& in = stream[k % stream.size()];
    const std::uint64_t t = 1000000 + k * 4000;
    in.t_us = in.thigh[0].t_sample_us = in.thigh[1].t_sample_us = in.torso.t_sample_us = t;
    benchmark::DoNotOptimize(c.Tick(in, 0.004));
  }
  return double(g_allocations.load() - before) / 100000.0;
}
}  // namespace

int main(int argc, char** argv) {
  bool figures = false;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--figures")) {
      figures = true;
    } else {
      args.push_back(argv[i]);
    }
  }
  int n = int(args.size());
  benchmark::Initialize(&n, args.data());
  if (!figures) {
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
  }
  FigureReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  if (!std::isfinite(reporter.median_ns)) {
    std::fprintf(stderr, "controller_bench: BM_BilateralTick reported no median\n");
    return 1;
  }
  std::printf("controller.tick_ns %.1f\n", reporter.median_ns);
  std::printf("controller.allocations_per_tick %.6f\n", AllocationsPerTick());
  return 0;
}
