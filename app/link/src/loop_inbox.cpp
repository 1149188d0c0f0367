#include <thread>

#include "exotune/link/server.hpp"

namespace exotune::link {

LoopInbox::LoopInbox(std::chrono::milliseconds apply_timeout) : apply_timeout_(apply_timeout) {}

bool LoopInbox::TakeEstop() noexcept {
  const std::uint32_t n = estops_received_.load(std::memory_order_acquire);
  if (n == estops_taken_) return false;
  estops_taken_ = n;
  return true;
}

const LoopCommand* LoopInbox::PendingCommand() noexcept {
  std::uint32_t expected = kPending;
  if (!state_.compare_exchange_strong(expected, kClaimed, std::memory_order_acq_rel))
    return nullptr;
  return &slot_;
}

void LoopInbox::Complete(const LoopVerdict& v) noexcept {
  verdict_ = v;
  state_.store(kDone, std::memory_order_release);
}

void LoopInbox::OnEstop() noexcept { estops_received_.fetch_add(1, std::memory_order_acq_rel); }

void LoopInbox::OnConsolePresence(bool present) noexcept {
  console_present_.store(present, std::memory_order_release);
  // Lost means: a console had control and is gone. A new one clears it.
  console_lost_.store(!present, std::memory_order_release);
}

LoopVerdict LoopInbox::Apply(const LoopCommand& cmd) {
  using Clock = std::chrono::steady_clock;
  // One caller (the link's cmd thread): the slot is empty here.
  if (state_.load(std::memory_order_acquire) != kEmpty) {
    LoopVerdict v;
    v.accepted = false;
    v.reason = Reason::kLoopTimeout;
    v.text = "the loop has not finished an earlier command; not applied";
    return v;
  }
  slot_ = cmd;
  state_.store(kPending, std::memory_order_release);
  const auto withdraw_at = Clock::now() + apply_timeout_;
  const auto give_up_at = withdraw_at + std::chrono::seconds(5);
  for (;;) {
    const std::uint32_t s = state_.load(std::memory_order_acquire);
    if (s == kDone) {
      LoopVerdict v = verdict_;
      state_.store(kEmpty, std::memory_order_release);
      return v;
    }
    const auto now = Clock::now();
    if (s == kPending && now >= withdraw_at) {
      std::uint32_t expected = kPending;
      if (state_.compare_exchange_strong(expected, kEmpty, std::memory_order_acq_rel)) {
        LoopVerdict v;
        v.accepted = false;
        v.reason = Reason::kLoopTimeout;
        v.text = "the control loop did not take the command in time; not applied";
        return v;
      }
    }
    if (s == kClaimed && now >= give_up_at) {
      LoopVerdict v;  // the loop claimed it and never finished: it is stuck
      v.accepted = false;
      v.reason = Reason::kLoopTimeout;
      v.text = "the control loop took the command and did not finish it";
      return v;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
}

}  // namespace exotune::link
