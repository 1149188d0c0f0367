// Serial byte streams (the IMUs' link): the seam and its termios implementation.
//
// @note Read/Write never throw and never block past their deadline. Construction (open
// and configure) throws std::system_error with the device path in the message.
// Thread safety: one reader and one writer thread may use a port at the same time.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "exotune/device/status.hpp"

namespace exotune::device {

class SerialPort {
 public:
  virtual ~SerialPort() = default;
  // Waits until at least one byte is available or the deadline passes, then reads what
  // is there (up to buf.size()). *n is the count read (0 on timeout or error).
  virtual Status Read(std::span<std::uint8_t> buf, std::size_t* n, Deadline deadline) = 0;
  // Writes all of `bytes`, waiting for room until the deadline.
  virtual Status Write(std::span<const std::uint8_t> bytes, Deadline deadline) = 0;
};

// A tty opened raw (cfmakeraw: 8N1, no echo, no line editing, no CR/LF mapping, no
// flow control), non-blocking, with the given baud rate.
class PosixSerialPort final : public SerialPort {
 public:
  PosixSerialPort(const std::string& path, int baud);
  ~PosixSerialPort() override;
  PosixSerialPort(const PosixSerialPort&) = delete;
  PosixSerialPort& operator=(const PosixSerialPort&) = delete;

  Status Read(std::span<std::uint8_t> buf, std::size_t* n, Deadline deadline) override;
  Status Write(std::span<const std::uint8_t> bytes, Deadline deadline) override;

  const std::string& path() const { return path_; }
  int fd() const { return fd_; }

  // true if `baud` is a rate termios supports (9600 ... 4000000).
  static bool SupportedBaud(int baud);

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace exotune::device
