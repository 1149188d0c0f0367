#include "runtime/rt_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "runtime/device_runtime.hpp"

namespace exotune::runtime {
namespace {

std::int64_t Ns(const timespec& t) { return std::int64_t(t.tv_sec) * 1'000'000'000 + t.tv_nsec; }
timespec Ts(std::int64_t ns) {
  timespec t;
  t.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  t.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return t;
}
std::int64_t NowNs(clockid_t c = CLOCK_MONOTONIC) {
  timespec t;
  clock_gettime(c, &t);
  return Ns(t);
}

}  // namespace

void MicrosHistogram::Add(double us) noexcept {
  if (!(us >= 0.0)) us = 0.0;
  const auto b = std::min<std::size_t>(static_cast<std::size_t>(us), kBins);
  ++bins_[b];
  ++n_;
  max_ = std::max(max_, us);
}

double MicrosHistogram::Percentile(double p) const {
  if (n_ == 0) return 0.0;
  const auto want = static_cast<std::uint64_t>(std::ceil(double(n_) * p / 100.0));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= std::max<std::uint64_t>(want, 1)) return double(b);
  }
  return max_;
}

RtLoop::RtLoop(DeviceRuntime* runtime, RtLoopOptions options) : rt_(runtime), opt_(options) {}

RtLoop::~RtLoop() {
  if (thread_.joinable()) thread_.join();
}

void RtLoop::Start() {
  running_ = true;
  thread_ = std::thread([this] { Run(); });
}

void RtLoop::Join() {
  if (thread_.joinable()) thread_.join();
}

LoopStats RtLoop::stats() const { return stats_; }

void RtLoop::Run() {
  pthread_setname_np(pthread_self(), "exotune-rt");
  // Real-time privileges when permitted; say clearly when not.
  std::string warn;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    stats_.memory_locked = true;
  } else {
    warn += std::string("mlockall failed (") + std::strerror(errno) +
            "): pages may fault in the loop; ";
  }
  sched_param sp{};
  sp.sched_priority = opt_.fifo_priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0) {
    stats_.realtime = true;
  } else {
    warn +=
        "SCHED_FIFO refused (no CAP_SYS_NICE / rtprio): running as a normal thread, "
        "expect more jitter; ";
  }
  if (opt_.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(opt_.cpu, &set);
    if (pthread_setaffinity_np(pthread_self(), sizeof set, &set) != 0)
      warn += "CPU affinity refused; ";
  }
  // A normal thread's timer slack is 50 us by default: that alone would be the jitter.
  prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
  stats_.warnings = warn;
  if (!warn.empty()) std::fprintf(stderr, "exotune-controller: warning: %s\n", warn.c_str());

  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / opt_.rate_hz));
  const std::int64_t t0 = NowNs();
  const std::int64_t cpu0 = NowNs(CLOCK_THREAD_CPUTIME_ID);
  const std::int64_t pcpu0 = NowNs(CLOCK_PROCESS_CPUTIME_ID);
  std::int64_t deadline = t0 + period_ns;
  std::int64_t prev_wake = 0;
  bool shutdown_sent = false;
  while (!rt_->finished()) {
    if (opt_.nap_us > 0) {
      // Intermediate wake-ups toward the deadline; the last sleep ends exactly on it.
      for (std::int64_t now = NowNs(); deadline - now > opt_.nap_us * 1000LL; now = NowNs()) {
        const timespec n = Ts(now + opt_.nap_us * 1000LL);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &n, nullptr) == EINTR) {
        }
      }
    }
    const timespec d = Ts(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &d, nullptr) == EINTR) {
    }
    const std::int64_t wake = NowNs();
    const double late_us = double(wake - deadline) * 1e-3;
    wake_.Add(late_us);
    if (prev_wake) jitter_.Add(std::abs(double(wake - prev_wake - period_ns)) * 1e-3);
    prev_wake = wake;
    TickTiming timing;
    timing.late_us = (wake - deadline) / 1000;
    rt_->Tick(static_cast<std::uint64_t>(wake / 1000), timing);
    const std::int64_t done = NowNs();
    compute_.Add(double(done - wake) * 1e-3);
    ++stats_.ticks;
    deadline += period_ns;
    if (done > deadline) {
      ++stats_.overruns;
      const std::int64_t missed = (done - deadline) / period_ns + 1;
      stats_.missed_deadlines += static_cast<std::uint64_t>(missed);
      deadline += missed * period_ns;
    }
    if (opt_.duration_s > 0.0 && !shutdown_sent && double(done - t0) * 1e-9 >= opt_.duration_s) {
      rt_->RequestShutdown();
      shutdown_sent = true;
    }
  }
  const std::int64_t t1 = NowNs();
  const double wall = double(t1 - t0);
  stats_.rate_hz = opt_.rate_hz;
  stats_.duration_s = wall * 1e-9;
  stats_.loop_cpu_pct = 100.0 * double(NowNs(CLOCK_THREAD_CPUTIME_ID) - cpu0) / wall;
  stats_.process_cpu_pct = 100.0 * double(NowNs(CLOCK_PROCESS_CPUTIME_ID) - pcpu0) / wall;
  stats_.jitter_p50_us = jitter_.Percentile(50);
  stats_.jitter_p99_us = jitter_.Percentile(99);
  stats_.jitter_max_us = jitter_.max();
  stats_.wake_p50_us = wake_.Percentile(50);
  stats_.wake_p99_us = wake_.Percentile(99);
  stats_.wake_max_us = wake_.max();
  stats_.compute_p50_us = compute_.Percentile(50);
  stats_.compute_p99_us = compute_.Percentile(99);
  stats_.compute_max_us = compute_.max();
  running_ = false;
}

}  // namespace exotune::runtime
