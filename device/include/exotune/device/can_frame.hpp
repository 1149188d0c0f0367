// A classic CAN 2.0 frame as the device layer sees it, independent of SocketCAN.
//
// Pure value type: no I/O. The SocketCAN transport converts to and from
// `struct can_frame`; the codecs read and write these.
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace exotune::device {

struct CanFrame {
  static constexpr std::uint32_t kMaxStandardId = 0x7FF;
  static constexpr std::uint32_t kMaxExtendedId = 0x1FFFFFFF;

  std::uint32_t id = 0;   // 11-bit (standard) or 29-bit (extended) identifier
  bool extended = false;  // 29-bit identifier
  bool rtr = false;       // remote transmission request (no data)
  bool error = false;     // a SocketCAN error frame (id holds CAN_ERR_* class bits)
  std::uint8_t dlc = 0;   // data length, 0..8
  std::array<std::uint8_t, 8> data{};

  std::span<const std::uint8_t> payload() const { return {data.data(), dlc}; }
  friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

}  // namespace exotune::device
