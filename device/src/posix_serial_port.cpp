// termios serial port. Raw mode matters: a cooked tty would turn 0x0D into 0x0A, eat
// 0x03 (^C) and 0x11/0x13 (XON/XOFF), corrupting binary MIP packets.
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "exotune/device/serial_port.hpp"

namespace exotune::device {
namespace {

speed_t BaudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    case 4000000:
      return B4000000;
    default:
      return B0;
  }
}

[[noreturn]] void Fail(const std::string& path, const char* what) {
  throw std::system_error(errno, std::generic_category(), path + ": " + what);
}

}  // namespace

bool PosixSerialPort::SupportedBaud(int baud) { return BaudConstant(baud) != B0; }

PosixSerialPort::PosixSerialPort(const std::string& path, int baud) : path_(path) {
  if (!SupportedBaud(baud)) {
    errno = EINVAL;
    Fail(path, "unsupported baud rate");
  }
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) Fail(path, "cannot open serial port");
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    const int e = errno;
    ::close(fd_);
    errno = e;
    Fail(path, "not a tty (tcgetattr)");
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB);
  // VMIN 1 with O_NONBLOCK: "no data" is EAGAIN, so read() == 0 means hang-up. (With
  // VMIN 0 and VTIME 0 Linux returns 0 for "no data" and a lost port is invisible.)
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, BaudConstant(baud));
  ::cfsetospeed(&tio, BaudConstant(baud));
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    const int e = errno;
    ::close(fd_);
    errno = e;
    Fail(path, "cannot configure serial port (tcsetattr)");
  }
  ::tcflush(fd_, TCIOFLUSH);
}

PosixSerialPort::~PosixSerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

Status PosixSerialPort::Read(std::span<std::uint8_t> buf, std::size_t* n, Deadline deadline) {
  *n = 0;
  if (buf.empty()) return {StatusCode::kInvalid, EINVAL};
  for (;;) {
    const ssize_t r = ::read(fd_, buf.data(), buf.size());
    if (r > 0) {
      *n = static_cast<std::size_t>(r);
      return Status::Ok();
    }
    // A tty whose other end hung up reads 0 (or EIO for a pty master gone).
    if (r == 0) return {StatusCode::kClosed, 0};
    if (errno == EIO) return {StatusCode::kClosed, EIO};
    if (errno == EINTR) continue;
    if (errno != EAGAIN) return {StatusCode::kIoError, errno};
    pollfd p{fd_, POLLIN, 0};
    const int pr = ::poll(&p, 1, deadline.RemainingMs());
    if (pr < 0 && errno != EINTR) return {StatusCode::kIoError, errno};
    if (pr == 0) return {StatusCode::kTimeout, 0};
    if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) {
      if (!(p.revents & POLLIN)) return {StatusCode::kClosed, 0};
    }
  }
}

Status PosixSerialPort::Write(std::span<const std::uint8_t> bytes, Deadline deadline) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno == EIO) return {StatusCode::kClosed, EIO};
    if (w < 0 && errno != EAGAIN) return {StatusCode::kIoError, errno};
    pollfd p{fd_, POLLOUT, 0};
    const int pr = ::poll(&p, 1, deadline.RemainingMs());
    if (pr < 0 && errno != EINTR) return {StatusCode::kIoError, errno};
    if (pr == 0) return {StatusCode::kTimeout, 0};
    if ((p.revents & (POLLHUP | POLLERR)) && !(p.revents & POLLOUT)) {
      return {StatusCode::kClosed, 0};
    }
  }
  return Status::Ok();
}

}  // namespace exotune::device
