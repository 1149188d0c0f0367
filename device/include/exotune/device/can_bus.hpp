// CAN buses: the seam (CanBus) and its SocketCAN implementation (STYLE.md R10).
//
// @note Send/Receive never throw and never block past their deadline; construction
// (socket, bind, options) throws std::system_error naming the interface.
// Thread safety: one sender and one receiver thread may share a bus.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "exotune/device/can_frame.hpp"
#include "exotune/device/status.hpp"

namespace exotune::device {

class CanBus {
 public:
  virtual ~CanBus() = default;
  // Queues one frame, waiting for room in the transmit queue until the deadline.
  virtual Status Send(const CanFrame& f, Deadline deadline) = 0;
  // Waits for one frame until the deadline. Error frames come back as
  // kErrorFrame/kBusOff/kBusErrorPassive with the frame in *f (f->error set).
  virtual Status Receive(CanFrame* f, Deadline deadline) = 0;
};

// What the controller last reported through error frames.
enum class CanControllerState : std::uint8_t {
  kActive,   // normal
  kWarning,  // error counters above 96
  kPassive,  // error-passive (above 127): termination, lone node or bitrate
  kBusOff,   // the controller stopped; needs a restart (restart-ms or ip link)
};
std::string_view ToString(CanControllerState s);

// The controller state one SocketCAN error frame (linux/can/error.h) reports: kBusOff
// for CAN_ERR_BUSOFF, kActive for CAN_ERR_RESTARTED, and for CAN_ERR_CRTL the state in
// data[1] (RX/TX_PASSIVE -> kPassive, RX/TX_WARNING -> kWarning, CRTL_ACTIVE -> kActive;
// the kernel's can_change_state() reports the way down as well as up). nullopt for a
// frame that is not an error frame or reports no state (protocol violation, no ACK,
// lost arbitration, transceiver, ...). Pure: SocketCanBus and Ak80Bus both judge error
// frames with it, so a bus without a kernel behind it (the simulator, tests) is judged
// the same way.
std::optional<CanControllerState> ErrorFrameState(const CanFrame& f);

// A receive filter, as SocketCAN's: a frame passes when (id & mask) == (want & mask).
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;  // match extended (29-bit) frames; else standard ones
  // Matches standard frames with exactly this ID.
  static CanFilter Standard(std::uint32_t id) { return {id, CanFrame::kMaxStandardId, false}; }
};

class SocketCanBus final : public CanBus {
 public:
  struct Options {
    std::vector<CanFilter> filters;  // empty: every data frame
    bool error_frames = true;        // subscribe to controller/bus error frames
    // Frames this process's other sockets (or other processes) on the same host sent
    // are looped back by the kernel by default; they are real bus traffic to us. Our
    // own frames are never received (CAN_RAW_RECV_OWN_MSGS stays off).
    bool drop_local_frames = false;  // drop frames that came from this host
  };
  struct Stats {
    std::atomic<std::uint64_t> sent{0};
    std::atomic<std::uint64_t> received{0};
    std::atomic<std::uint64_t> error_frames{0};
    std::atomic<std::uint64_t> local_dropped{0};
    std::atomic<std::uint64_t> send_timeouts{0};
    std::atomic<std::uint64_t> bus_off_events{0};
    std::atomic<std::uint64_t> passive_events{0};  // transitions into error-passive
  };

  SocketCanBus(const std::string& interface, const Options& options);
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  Status Send(const CanFrame& f, Deadline deadline) override;
  Status Receive(CanFrame* f, Deadline deadline) override;

  CanControllerState state() const { return state_.load(); }
  const Stats& stats() const { return stats_; }
  const std::string& interface() const { return interface_; }
  int fd() const { return fd_; }

 private:
  Status OnErrorFrame(const CanFrame& f);

  std::string interface_;
  Options options_;
  int fd_ = -1;
  std::atomic<CanControllerState> state_{CanControllerState::kActive};
  Stats stats_;
};

}  // namespace exotune::device
