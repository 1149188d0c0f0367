#include "exotune/device/status.hpp"

namespace exotune::device {

std::string_view ToString(StatusCode c) {
  switch (c) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kTimeout:
      return "timeout";
    case StatusCode::kClosed:
      return "closed by the other end";
    case StatusCode::kIoError:
      return "I/O error";
    case StatusCode::kBusOff:
      return "CAN bus-off";
    case StatusCode::kBusErrorPassive:
      return "CAN error-passive";
    case StatusCode::kInterfaceDown:
      return "CAN interface down";
    case StatusCode::kErrorFrame:
      return "CAN error frame";
    case StatusCode::kInvalid:
      return "invalid argument";
    case StatusCode::kNack:
      return "command refused (NACK)";
  }
  return "unknown";
}

int Deadline::RemainingMs() const {
  const auto left = at - Clock::now();
  if (left <= Clock::duration::zero()) return 0;
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(left).count();
  return static_cast<int>((us + 999) / 1000);
}

}  // namespace exotune::device
