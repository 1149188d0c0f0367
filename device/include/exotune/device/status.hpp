// Status and deadlines of device calls (STYLE.md R8: errors are data on the real-time
// path; only setup code throws).
#pragma once

#include <chrono>
#include <cstdint>
#include <string_view>

namespace exotune::device {

enum class StatusCode : std::uint8_t {
  kOk,
  kTimeout,          // nothing arrived (or could be sent) before the deadline
  kClosed,           // the other end went away (serial hang-up, device unplugged)
  kIoError,          // a system call failed; Status::sys_errno says why
  kBusOff,           // CAN controller is bus-off
  kBusErrorPassive,  // CAN controller error-passive (bad termination, lone node, bitrate)
  kInterfaceDown,    // CAN interface down (ENETDOWN)
  kErrorFrame,       // an error frame was received (details in the frame)
  kInvalid,          // a bad argument (a programming error at the call site)
  kNack,             // the device answered a command with a NACK
};

struct Status {
  StatusCode code = StatusCode::kOk;
  int sys_errno = 0;  // errno of the failing call, when there is one

  bool ok() const { return code == StatusCode::kOk; }
  static Status Ok() { return {}; }
  friend bool operator==(const Status&, const Status&) = default;
};

std::string_view ToString(StatusCode c);

// An absolute point in time on CLOCK_MONOTONIC (std::chrono::steady_clock on Linux).
using Clock = std::chrono::steady_clock;
struct Deadline {
  Clock::time_point at;

  static Deadline In(std::chrono::microseconds d) { return {Clock::now() + d}; }
  static Deadline Now() { return {Clock::now()}; }  // poll once, never wait
  // Milliseconds left for poll(2), rounded up, >= 0.
  int RemainingMs() const;
  bool Passed() const { return Clock::now() >= at; }
};

}  // namespace exotune::device
