#include "exotune/device/sim/virtual_can_bus.hpp"

namespace exotune::device::sim {

VirtualCanBus::Endpoint* VirtualCanBus::Connect() {
  std::lock_guard<std::mutex> l(mu_);
  endpoints_.push_back(std::unique_ptr<Endpoint>(new Endpoint(this)));
  return endpoints_.back().get();
}

void VirtualCanBus::SetDown(bool down) {
  std::lock_guard<std::mutex> l(mu_);
  down_ = down;
}

void VirtualCanBus::SetBusOff(bool bus_off) {
  std::lock_guard<std::mutex> l(mu_);
  bus_off_ = bus_off;
}

void VirtualCanBus::Endpoint::DropNextSent(int n) {
  std::lock_guard<std::mutex> l(mu_);
  drop_next_ = n;
}

std::size_t VirtualCanBus::Endpoint::pending() const {
  std::lock_guard<std::mutex> l(mu_);
  return queue_.size();
}

Status VirtualCanBus::Endpoint::Send(const CanFrame& f, Deadline) {
  if (f.dlc > 8) return {StatusCode::kInvalid, 0};
  {
    std::lock_guard<std::mutex> l(mu_);
    if (drop_next_ != 0) {
      if (drop_next_ > 0) --drop_next_;
      return Status::Ok();  // lost on the wire: the sender cannot tell
    }
  }
  std::lock_guard<std::mutex> l(bus_->mu_);
  if (bus_->down_) return {StatusCode::kInterfaceDown, 0};
  if (bus_->bus_off_) return {StatusCode::kBusOff, 0};
  for (auto& ep : bus_->endpoints_) {
    if (ep.get() == this) continue;
    {
      std::lock_guard<std::mutex> el(ep->mu_);
      if (ep->queue_.size() >= kQueueLimit) ep->queue_.pop_front();  // overrun: oldest lost
      ep->queue_.push_back(f);
    }
    ep->cv_.notify_one();
  }
  return Status::Ok();
}

Status VirtualCanBus::Endpoint::Receive(CanFrame* f, Deadline deadline) {
  std::unique_lock<std::mutex> l(mu_);
  if (!cv_.wait_until(l, deadline.at, [this] { return !queue_.empty(); })) {
    return {StatusCode::kTimeout, 0};
  }
  *f = queue_.front();
  queue_.pop_front();
  return Status::Ok();
}

}  // namespace exotune::device::sim
