// The device end of a pseudo-terminal pair: a simulated serial device (a GX5) on a real
// tty. The master side is this SerialPort; the slave's path (/dev/pts/N) is what the
// daemon opens, as it would open /dev/ttyACM0. For `exotune-controller sim-rig`, which
// puts the simulated exoskeleton behind real interfaces (app/controller/README.md).
//
// The slave stays open here too, so the master never reads EIO while no host has the
// port open (Linux reports a pty whose slave is closed as hung up). HangUp() closes
// both ends: the host's next read sees the hang-up, as with an unplugged USB adapter.
//
// @note Construction throws std::system_error; Read/Write never block past their
// deadline. Thread safety: one reader and one writer thread.
#pragma once

#include <string>

#include "exotune/device/serial_port.hpp"

namespace exotune::device::sim {

class PtyWire final : public SerialPort {
 public:
  PtyWire();
  ~PtyWire() override;
  PtyWire(const PtyWire&) = delete;
  PtyWire& operator=(const PtyWire&) = delete;

  Status Read(std::span<std::uint8_t> buf, std::size_t* n, Deadline deadline) override;
  Status Write(std::span<const std::uint8_t> bytes, Deadline deadline) override;

  // Writes what the tty takes now, without waiting; *written is the count (kOk with
  // *written < size: the tty is full).
  Status WriteSome(std::span<const std::uint8_t> bytes, std::size_t* written);

  const std::string& slave_path() const { return slave_path_; }
  int fd() const { return master_; }  // -1 after HangUp
  void HangUp();
  bool hung_up() const { return master_ < 0; }

 private:
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

}  // namespace exotune::device::sim
