// Lock-free single-producer single-consumer queue: how telemetry and recorded inputs
// leave the real-time loop without blocking it (DESIGN.md section 5, STYLE.md R2).
//
//   producer (the loop):  TryPush(v)   wait-free, no allocation, no system call
//   consumer (one thread): TryPop(&v)  wait-free
//
// A full queue refuses the push and counts it: the loop never waits for a consumer.
// Storage lives inside the object: create it once, before the loop starts.
// @note Thread safety: exactly one producer thread and one consumer thread.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace exotune::runtime {

template <class T, std::size_t Capacity>
class SpscQueue {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "power of two");
  static_assert(std::is_trivially_copyable_v<T>, "T crosses threads by copy");

 public:
  static constexpr std::size_t kCapacity = Capacity;

  bool TryPush(const T& v) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ >= Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ >= Capacity) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & (Capacity - 1)] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  bool TryPop(T* out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    *out = slots_[tail & (Capacity - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::size_t kLine = 64;
  alignas(kLine) std::atomic<std::size_t> head_{0};
  std::size_t tail_cache_ = 0;
  std::atomic<std::uint64_t> dropped_{0};
  alignas(kLine) std::atomic<std::size_t> tail_{0};
  std::size_t head_cache_ = 0;
  alignas(kLine) std::array<T, Capacity> slots_{};
};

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
