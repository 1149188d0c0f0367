// Wake-up from the RT thread to a link thread without a lock: a futex word.
// Notify() is an atomic increment plus, only when someone sleeps, one FUTEX_WAKE system
// call (non-blocking; what a condition-variable signal costs, without the mutex).
// Header-only, no DDS: the daemon's loop signals its telemetry bridge with it too.
//
//   producer (any thread, RT included): queue.TryPush(x); notifier.Notify();
//   consumer: const auto seen = n.value(); drain the queue; n.WaitFor(seen, timeout);
//
// @note Thread safety: any number of notifiers; waiters compare against the value they
// read before draining, so a Notify() between the drain and the wait is never lost.
#pragma once

#include <linux/futex.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>

namespace exotune::link {

class Notifier {
 public:
  void Notify() noexcept {
    seq_.fetch_add(1, std::memory_order_seq_cst);
    if (waiters_.load(std::memory_order_seq_cst) != 0)
      syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&seq_), FUTEX_WAKE_PRIVATE, 1, nullptr,
              nullptr, 0);
  }
  std::uint32_t value() const noexcept { return seq_.load(std::memory_order_seq_cst); }
  // Sleeps until value() != seen or the timeout passes.
  void WaitFor(std::uint32_t seen, std::chrono::microseconds timeout) noexcept {
    waiters_.fetch_add(1, std::memory_order_seq_cst);
    if (seq_.load(std::memory_order_seq_cst) == seen) {
      timespec ts{};
      ts.tv_sec = static_cast<time_t>(timeout.count() / 1000000);
      ts.tv_nsec = static_cast<long>((timeout.count() % 1000000) * 1000);
      syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&seq_), FUTEX_WAIT_PRIVATE, seen, &ts,
              nullptr, 0);
    }
    waiters_.fetch_sub(1, std::memory_order_seq_cst);
  }

 private:
  static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
  std::atomic<std::uint32_t> seq_{0};
  std::atomic<std::uint32_t> waiters_{0};
};

}  // namespace exotune::link
