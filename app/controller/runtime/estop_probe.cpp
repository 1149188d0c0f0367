#include "runtime/estop_probe.hpp"

#include <time.h>

#include "runtime/device_runtime.hpp"

namespace exotune::runtime {

EstopFrameProbe::EstopFrameProbe(device::CanBus* bus, const device::ak80::FirmwareProfile& profile,
                                 const std::array<int, 2>& motor_ids)
    : bus_(bus), motor_ids_(motor_ids) {
  for (std::size_t i = 0; i < zero_.size(); ++i)
    zero_[i] =
        device::ak80::EncodeCommand(profile, motor_ids_[i], device::ak80::MitCommand{}).frame;
}

device::Status EstopFrameProbe::Send(const device::CanFrame& f, device::Deadline deadline) {
  const device::Status s = bus_->Send(f, deadline);
  if (rt_ == nullptr) return s;
  // The loop took a new e-stop since the last frame: the next zero frame is its.
  if (const std::uint32_t e = rt_->estops_taken(); e != seen_) {
    seen_ = e;
    armed_ = true;
  }
  if (!armed_ || !s.ok()) return s;
  for (std::size_t i = 0; i < zero_.size(); ++i) {
    if (f != zero_[i]) continue;
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    const Frame noted{static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
                          static_cast<std::uint64_t>(ts.tv_nsec) / 1000u,
                      motor_ids_[i], seen_};
    if (!queue_.TryPush(noted)) dropped_.fetch_add(1, std::memory_order_relaxed);
    armed_ = false;
    break;
  }
  return s;
}

}  // namespace exotune::runtime
