#include "exotune/device/sim/pty_wire.hpp"

#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace exotune::device::sim {
namespace {

Status FromErrno(int e) {
  // EIO on a master: the slave side is gone (no process has it open).
  if (e == EIO) return {StatusCode::kClosed, e};
  return {StatusCode::kIoError, e};
}

}  // namespace

PtyWire::PtyWire() {
  termios tio{};
  cfmakeraw(&tio);  // no echo, no line editing: MIP is binary
  char name[128] = {};
  if (openpty(&master_, &slave_, name, &tio, nullptr) != 0)
    throw std::system_error(errno, std::generic_category(), "openpty");
  slave_path_ = name;
  for (int fd : {master_, slave_}) {
    const int flags = fcntl(fd, F_GETFL);
    if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0 ||
        fcntl(fd, F_SETFD, FD_CLOEXEC) != 0) {
      const int e = errno;
      ::close(master_);
      ::close(slave_);
      throw std::system_error(e, std::generic_category(), "pty " + slave_path_ + ": fcntl");
    }
  }
}

PtyWire::~PtyWire() { HangUp(); }

void PtyWire::HangUp() {
  if (master_ >= 0) ::close(master_);
  if (slave_ >= 0) ::close(slave_);
  master_ = slave_ = -1;
}

Status PtyWire::Read(std::span<std::uint8_t> buf, std::size_t* n, Deadline deadline) {
  *n = 0;
  if (master_ < 0) return {StatusCode::kClosed, 0};
  for (;;) {
    const ssize_t r = ::read(master_, buf.data(), buf.size());
    if (r > 0) {
      *n = std::size_t(r);
      return Status::Ok();
    }
    if (r < 0 && errno == EINTR) continue;
    if (r < 0 && errno != EAGAIN) return FromErrno(errno);
    if (deadline.Passed()) return {StatusCode::kTimeout, 0};
    pollfd p{master_, POLLIN, 0};
    if (::poll(&p, 1, deadline.RemainingMs()) < 0 && errno != EINTR) return FromErrno(errno);
  }
}

Status PtyWire::Write(std::span<const std::uint8_t> bytes, Deadline deadline) {
  for (std::size_t done = 0;;) {
    std::size_t n = 0;
    const Status s = WriteSome(bytes.subspan(done), &n);
    done += n;
    if (!s.ok() || done == bytes.size()) return s;
    if (deadline.Passed()) return {StatusCode::kTimeout, 0};
    pollfd p{master_, POLLOUT, 0};
    if (::poll(&p, 1, deadline.RemainingMs()) < 0 && errno != EINTR) return FromErrno(errno);
  }
}

Status PtyWire::WriteSome(std::span<const std::uint8_t> bytes, std::size_t* written) {
  *written = 0;
  if (master_ < 0) return {StatusCode::kClosed, 0};
  while (*written < bytes.size()) {
    const ssize_t w = ::write(master_, bytes.data() + *written, bytes.size() - *written);
    if (w > 0) {
      *written += std::size_t(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno == EAGAIN) return Status::Ok();
    return FromErrno(errno);
  }
  return Status::Ok();
}

}  // namespace exotune::device::sim
