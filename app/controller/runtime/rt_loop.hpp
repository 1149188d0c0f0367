// The real-time loop thread (STYLE.md R2): absolute deadlines on CLOCK_MONOTONIC with
// clock_nanosleep(TIMER_ABSTIME), SCHED_FIFO and mlockall when permitted (a clear
// warning when not), timer slack 1 ns, and the loop statistics the daemon reports
// (--stats-json) and the bench reads.
//
// Period jitter: |actual period - nominal period| between consecutive wake-ups.
// Wake latency: wake-up minus deadline. Overrun: a tick whose work ended after the next
// deadline (the missed deadlines are skipped, not caught up: the loop re-aligns to the
// next future deadline). Histograms have 1 us bins up to 50 ms, so percentiles cost no
// allocation in the loop.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace exotune::runtime {

class DeviceRuntime;

// Fixed-bin histogram of microseconds. @note Add() is real-time safe.
class MicrosHistogram {
 public:
  static constexpr std::size_t kBins = 50'000;
  MicrosHistogram() : bins_(kBins + 1, 0) {}
  void Add(double us) noexcept;
  double Percentile(double p) const;  // p in [0, 100]; 0 if empty
  double max() const { return max_; }
  std::uint64_t count() const { return n_; }

 private:
  std::vector<std::uint32_t> bins_;  // allocated once, before the loop
  std::uint64_t n_ = 0;
  double max_ = 0.0;
};

struct LoopStats {
  double rate_hz = 0.0;
  double duration_s = 0.0;
  std::uint64_t ticks = 0, overruns = 0, missed_deadlines = 0;
  double jitter_p50_us = 0, jitter_p99_us = 0, jitter_max_us = 0;
  double wake_p50_us = 0, wake_p99_us = 0, wake_max_us = 0;
  double compute_p50_us = 0, compute_p99_us = 0, compute_max_us = 0;
  double loop_cpu_pct = 0;     // the loop thread's CPU time / wall time
  double process_cpu_pct = 0;  // the whole process (simulator, recorder, link threads)
  bool realtime = false;       // SCHED_FIFO granted
  bool memory_locked = false;
  std::string warnings;
};

struct RtLoopOptions {
  double rate_hz = 250.0;
  double duration_s = 0.0;  // > 0: RequestShutdown after this long
  int fifo_priority = 80;
  int cpu = -1;  // pin to this CPU (-1: no affinity)
  // > 0: sleep toward the deadline in steps of at most this long [us] (a virtual CPU
  // left idle for a whole period wakes late; short naps keep it awake). 0: one sleep.
  int nap_us = 0;
};

class RtLoop {
 public:
  RtLoop(DeviceRuntime* runtime, RtLoopOptions options);
  ~RtLoop();
  // Starts the thread; returns at once. The thread ends when the runtime is finished.
  void Start();
  void Join();
  bool running() const { return running_.load(); }
  LoopStats stats() const;  // after Join()

 private:
  void Run();
  DeviceRuntime* rt_;
  RtLoopOptions opt_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  MicrosHistogram jitter_, wake_, compute_;
  LoopStats stats_;
};

}  // namespace exotune::runtime
