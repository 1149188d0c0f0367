// Lock-free single-producer single-consumer queue: how telemetry leaves the real-time
// loop (DESIGN.md section 5: "nothing in the loop blocks on DDS").
//
//   producer (the RT loop):  queue.TryPush(sample)   wait-free, no allocation, no syscall
//   consumer (a link thread): queue.TryPop(&sample)  wait-free
//
// Capacity is a power of two fixed at compile time; the storage lives inside the object
// (allocate the queue once, before the loop starts). A full queue refuses the push and
// counts it in dropped(): the loop never waits for the consumer.
//
// @note Thread safety: exactly one producer thread and one consumer thread.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

namespace exotune::link {

template <class T, std::size_t Capacity>
class SpscQueue {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "power of two");
  static_assert(std::is_trivially_copyable_v<T>, "T crosses threads by copy");

 public:
  static constexpr std::size_t kCapacity = Capacity;

  // Producer side. False (and dropped() + 1) when full.
  bool TryPush(const T& v) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ >= Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ >= Capacity) {
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & (Capacity - 1)] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer side. False when empty.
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

  // Approximate from either side.
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  // Pushes refused because the queue was full (read from any thread).
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::size_t kLine = 64;
  alignas(kLine) std::atomic<std::size_t> head_{0};  // written by the producer
  std::size_t tail_cache_ = 0;                       // producer's view of tail_
  std::atomic<std::uint64_t> dropped_{0};
  alignas(kLine) std::atomic<std::size_t> tail_{0};  // written by the consumer
  std::size_t head_cache_ = 0;                       // consumer's view of head_
  alignas(kLine) std::array<T, Capacity> slots_{};
};

}  // namespace exotune::link
