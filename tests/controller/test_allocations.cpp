// Zero heap allocations across 100,000 ticks: every operator new is counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "test_util.hpp"

// GCC sees free() paired with our operator new and warns; the pairing is ours.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace exotune::controller {

TEST(Allocations, CounterSeesAnAllocation) {
  const long before = g_allocations.load();
  auto* p = new int(3);
  EXPECT_EQ(g_allocations.load(), before + 1);
  delete p;
}

TEST(Allocations, NoneAcross100000Ticks) {
  auto c = testing::MakeAssistingController();
  std::vector<ControllerInput> inputs(1000);
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const double ph = 2.0 * 3.14159265 * double(k) / 275.0;
    inputs[k] = testing::MakeInput(0.3 * std::sin(ph), -0.3 * std::sin(ph), 0.1, 0);
    inputs[k].heel_strike = {-1, -1};
    inputs[k].thigh[0].accel_normal_mps2 = (k % 275 < 3) ? 40.0 : 0.0;
  }
  double sink = 0.0;
  const long before = g_allocations.load();
  for (int k = 0; k < 100000; ++k) {
    auto& in = inputs[std::size_t(k) % inputs.size()];
    const std::uint64_t t = 1000000 + std::uint64_t(k) * 4000;
    in.t_us = in.thigh[0].t_sample_us = in.thigh[1].t_sample_us = in.torso.t_sample_us = t;
    sink += c.Tick(in, testing::kDt_s).side[0].tau_cmd_Nm;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(c.fault(), Fault::kNone);
  EXPECT_NE(sink, 0.0);  // the ticks did real work
}

}  // namespace exotune::controller
