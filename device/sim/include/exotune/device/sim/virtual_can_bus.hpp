// An in-process CAN bus: every endpoint is a CanBus; a frame sent on one endpoint is
// delivered to every other endpoint (never back to its sender, like CAN_RAW without
// RECV_OWN_MSGS). For the simulated exoskeleton and tests.
//
// Thread safety: endpoints may be used from different threads.
#pragma once

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <vector>

#include "exotune/device/can_bus.hpp"

namespace exotune::device::sim {

class VirtualCanBus {
 public:
  class Endpoint final : public CanBus {
   public:
    Status Send(const CanFrame& f, Deadline deadline) override;
    Status Receive(CanFrame* f, Deadline deadline) override;
    // Fault injection: frames this endpoint sends are silently lost while > 0
    // (decremented per frame); -1 loses everything.
    void DropNextSent(int n);
    std::size_t pending() const;

   private:
    friend class VirtualCanBus;
    explicit Endpoint(VirtualCanBus* bus) : bus_(bus) {}
    VirtualCanBus* bus_;
    mutable std::mutex mu_;
    std::condition_variable cv_;
    std::deque<CanFrame> queue_;
    int drop_next_ = 0;
  };

  // The endpoint lives as long as the bus.
  Endpoint* Connect();
  // While down, Send fails with kInterfaceDown (a CAN interface that is down).
  void SetDown(bool down);
  // While bus-off, Send fails with kBusOff on every endpoint (the host's controller
  // takes no part on the bus until it restarts). The error frames that report bus-off
  // and the restart are the simulator's to send (SimExoskeleton, from its controller).
  void SetBusOff(bool bus_off);

  static constexpr std::size_t kQueueLimit = 256;  // per endpoint, like a socket buffer

 private:
  std::mutex mu_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
  bool down_ = false;
  bool bus_off_ = false;
};

}  // namespace exotune::device::sim
