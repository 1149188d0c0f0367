// A MIP device on a serial port: the streaming parser fed from the port, commands with
// ACK/NACK and timeouts, and the GX5 start-up sequence (PROTOCOLS.md 3.3).
//
// Thread safety: one thread (the IMU reader) owns a MipStream.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "exotune/device/mip_codec.hpp"
#include "exotune/device/serial_port.hpp"
#include "exotune/device/status.hpp"

namespace exotune::device {

class MipStream {
 public:
  explicit MipStream(SerialPort* port,
                     std::chrono::microseconds packet_timeout = std::chrono::milliseconds(100))
      : port_(port), parser_(static_cast<std::uint64_t>(packet_timeout.count())) {}

  // One read from the port (waiting until the deadline for data), fed to the parser.
  // kTimeout when nothing arrived; kClosed when the port went away.
  Status Pump(Deadline deadline);
  // The next parsed event (packets and rejected stretches), if any.
  bool Next(mip::Event* ev);

  // Sends `packet` (a command to `descriptor_set`/`command`) and waits for its ACK or
  // NACK until the deadline. Data packets that arrive meanwhile are counted and dropped.
  // kNack with *ack set when refused; kTimeout when no answer came. `reply` (if given)
  // receives the packet that carried the ACK/NACK (with any reply fields, e.g. a rate).
  Status Command(std::span<const std::uint8_t> packet, std::uint8_t descriptor_set,
                 std::uint8_t command, Deadline deadline, mip::Ack* ack = nullptr,
                 mip::Packet* reply = nullptr);

  const mip::ParserStats& stats() const { return parser_.stats(); }
  std::uint64_t dropped_while_commanding() const { return dropped_; }

 private:
  static std::uint64_t NowUs();

  SerialPort* port_;
  mip::Parser parser_;
  std::array<std::uint8_t, 512> buf_{};
  std::uint64_t dropped_ = 0;
};

// What the GX5 should stream. Decimation = base rate / desired rate.
struct Gx5StreamConfig {
  std::vector<mip::StreamEntry> imu = {{0x04, 1}, {0x05, 1}, {0x12, 1}};
  std::vector<mip::StreamEntry> filter = {{0x11, 1}, {0x10, 1}, {0x05, 1}};
  // The rate both streams should deliver [Hz]. > 0: the start-up reads the device's IMU
  // and filter base rates (Get Base Rate) and sets every entry's decimation to
  // base / sample_rate_hz; a base rate that is not a whole multiple of it fails the
  // start-up (kInvalid, the step says which rate). 0: the decimations above are sent
  // as they are and the base rates are not read.
  double sample_rate_hz = 0.0;
};

// What the start-up read and sent (base rates 0 when not read).
struct Gx5StartupInfo {
  std::uint16_t imu_base_rate_hz = 0, filter_base_rate_hz = 0;
  std::uint16_t imu_decimation = 0, filter_decimation = 0;  // of the first entry
};

// Ping, set idle, (with a sample rate: get IMU base rate, get filter base rate), IMU
// format, filter format, enable both streams, resume; each step waits for its ACK for
// up to `per_command`. On failure *failed_step names the step (and, for a base rate
// that does not fit the sample rate, both rates).
Status ConfigureGx5(MipStream& stream, const Gx5StreamConfig& config,
                    std::chrono::milliseconds per_command, std::string* failed_step,
                    Gx5StartupInfo* info = nullptr);

}  // namespace exotune::device
