// SpscQueue and LatestValue: order, refusal when full, no allocation on the RT side,
// and whole values across threads.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <exotune/link/latest_value.hpp>
#include <exotune/link/spsc_queue.hpp>
#include <exotune/link/types.hpp>
#include <new>
#include <thread>

namespace {

std::atomic<long> g_news{0};

}  // namespace

void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace exotune::link {
namespace {

TEST(SpscQueue, KeepsFifoOrderAndRefusesWhenFull) {
  auto q = std::make_unique<SpscQueue<int, 4>>();
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q->TryPush(i));
  EXPECT_FALSE(q->TryPush(99));
  EXPECT_EQ(q->dropped(), 1u);
  int v = -1;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(q->TryPop(&v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q->TryPop(&v));
}

TEST(SpscQueue, PushOfTelemetryAllocatesNothing) {
  auto q = std::make_unique<SpscQueue<TelemetrySample, 1024>>();
  TelemetrySample s;
  const long before = g_news.load();
  for (int i = 0; i < 5000; ++i) {
    s.seq = static_cast<std::uint64_t>(i);
    q->TryPush(s);
  }
  EXPECT_EQ(g_news.load(), before);
  EXPECT_EQ(q->dropped(), 5000u - 1024u);
}

TEST(SpscQueue, ProducerAndConsumerThreadsSeeEverySampleInOrder) {
  auto q = std::make_unique<SpscQueue<std::uint64_t, 64>>();
  constexpr std::uint64_t kN = 200000;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kN;) {
      if (q->TryPush(i)) ++i;
    }
  });
  std::uint64_t expect = 0, v = 0;
  while (expect < kN) {
    if (q->TryPop(&v)) {
      ASSERT_EQ(v, expect);
      ++expect;
    }
  }
  producer.join();
}

struct Wide {
  std::uint64_t a = 0, b = 0, c = 0, d = 0;
};

TEST(LatestValue, ReaderGetsNewestWholeValueNeverTorn) {
  auto box = std::make_unique<LatestValue<Wide>>();
  Wide w;
  EXPECT_FALSE(box->Load(&w));
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= 100000; ++i) box->Store({i, i, i, i});
    done = true;
  });
  std::uint64_t last = 0;
  while (!done.load()) {
    if (box->Load(&w)) {
      ASSERT_TRUE(w.a == w.b && w.b == w.c && w.c == w.d);
      ASSERT_GE(w.a, last);
      last = w.a;
    }
  }
  writer.join();
  if (box->Load(&w)) last = w.a;
  EXPECT_EQ(last, 100000u);  // the newest value is never lost
}

TEST(LatestValue, StoreAllocatesNothing) {
  auto box = std::make_unique<LatestValue<DeviceStatus>>();
  DeviceStatus s;
  const long before = g_news.load();
  for (int i = 0; i < 1000; ++i) {
    s.ticks = static_cast<std::uint64_t>(i);
    box->Store(s);
  }
  EXPECT_EQ(g_news.load(), before);
}

}  // namespace
}  // namespace exotune::link
