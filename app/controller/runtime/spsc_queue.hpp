// How telemetry and recorded inputs leave the real-time loop without blocking it
// (DESIGN.md section 5, STYLE.md R2): the lock-free single-producer single-consumer
// queue (app/link/include/exotune/link/spsc_queue.hpp), and LatestValue for status.
// @note Thread safety: exactly one producer thread and one consumer thread.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "../../link/include/exotune/link/notifier.hpp"
#include "../../link/include/exotune/link/spsc_queue.hpp"

namespace exotune::runtime {

// The one SPSC queue of the project is the link's (header-only, no DDS in it), so the
// loop's telemetry and recording queues and the link's are the same code.
template <class T, std::size_t Capacity>
using SpscQueue = link::SpscQueue<T, Capacity>;
// The futex word a producer bumps after a push so its consumer sleeps until then
// (wait-free for the producer: one FUTEX_WAKE only while the consumer sleeps).
using link::Notifier;

// The latest value of a trivially copyable struct, written by one thread (the loop,
// wait-free) and read by others (status requests): a triple buffer. Readers serialise
// among themselves with a mutex the writer never touches.
template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  void Write(const T& v) noexcept {
    slots_[back_] = v;
    back_ = static_cast<std::uint8_t>(
        shared_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel) &
        kIndex);
  }
  // Called with the readers' mutex held (see DeviceRuntime::status()).
  T Read() noexcept {
    if (shared_.load(std::memory_order_acquire) & kFresh) {
      front_ =
          static_cast<std::uint8_t>(shared_.exchange(front_, std::memory_order_acq_rel) & kIndex);
    }
    return slots_[front_];
  }

 private:
  static constexpr std::uint8_t kFresh = 4, kIndex = 3;
  std::array<T, 3> slots_{};
  std::uint8_t back_ = 0;                // writer's slot
  std::uint8_t front_ = 1;               // reader's slot
  std::atomic<std::uint8_t> shared_{2};  // the third slot (+ fresh bit)
};

}  // namespace exotune::runtime
