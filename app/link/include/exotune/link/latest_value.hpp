// Latest-value mailbox (triple buffer): one writer publishes a whole value, one reader
// takes the newest one. Neither side ever waits and the reader never sees a torn value.
// Used for the device status, which the RT loop updates every tick.
//
// @note Thread safety: exactly one writer thread and one reader thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>

namespace exotune::link {

template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "T crosses threads by copy");

 public:
  // Writer side: wait-free, no allocation.
  void Store(const T& v) noexcept {
    buf_[back_] = v;
    // Swap the back buffer with the middle one and mark it fresh.
    const std::uint8_t old =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }

  // Reader side: copies the newest value into *out; false if nothing new since the last
  // successful Load (then *out is untouched).
  bool Load(T* out) noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    *out = buf_[front_];
    return true;
  }

 private:
  static constexpr std::uint8_t kIndex = 3;
  static constexpr std::uint8_t kFresh = 4;
  std::array<T, 3> buf_{};
  std::uint8_t back_ = 0;                // writer's
  std::atomic<std::uint8_t> middle_{1};  // shared: index | fresh bit
  std::uint8_t front_ = 2;               // reader's
};

}  // namespace exotune::link
