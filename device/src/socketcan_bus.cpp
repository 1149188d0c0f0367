// SocketCAN (CAN_RAW) transport. Error-frame layout: linux/can/error.h.
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "exotune/device/can_bus.hpp"

namespace exotune::device {
namespace {

[[noreturn]] void Fail(int fd, const std::string& iface, const char* what) {
  const int e = errno;
  if (fd >= 0) ::close(fd);
  throw std::system_error(e, std::generic_category(), "CAN interface " + iface + ": " + what);
}

can_frame ToKernel(const CanFrame& f) {
  can_frame k{};
  k.can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  if (f.rtr) k.can_id |= CAN_RTR_FLAG;
  if (f.error) k.can_id = (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  k.len = f.dlc;
  std::memcpy(k.data, f.data.data(), f.dlc);
  return k;
}

CanFrame FromKernel(const can_frame& k) {
  CanFrame f;
  f.error = (k.can_id & CAN_ERR_FLAG) != 0;
  f.extended = !f.error && (k.can_id & CAN_EFF_FLAG) != 0;
  f.rtr = !f.error && (k.can_id & CAN_RTR_FLAG) != 0;
  f.id = f.error      ? (k.can_id & CAN_ERR_MASK)
         : f.extended ? (k.can_id & CAN_EFF_MASK)
                      : (k.can_id & CAN_SFF_MASK);
  f.dlc = k.len > 8 ? 8 : k.len;
  std::memcpy(f.data.data(), k.data, f.dlc);
  return f;
}

Status FromErrno(int e) {
  if (e == ENETDOWN || e == ENXIO || e == ENODEV) return {StatusCode::kInterfaceDown, e};
  return {StatusCode::kIoError, e};
}

}  // namespace

std::string_view ToString(CanControllerState s) {
  switch (s) {
    case CanControllerState::kActive:
      return "error-active";
    case CanControllerState::kWarning:
      return "error-warning";
    case CanControllerState::kPassive:
      return "error-passive";
    case CanControllerState::kBusOff:
      return "bus-off";
  }
  return "unknown";
}

SocketCanBus::SocketCanBus(const std::string& interface, const Options& options)
    : interface_(interface), options_(options) {
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    errno = EINVAL;
    Fail(-1, interface, "bad interface name");
  }
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0)
    Fail(-1, interface, "cannot create a CAN_RAW socket (is the can-raw module loaded?)");
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) Fail(fd_, interface, "no such interface");

  std::vector<can_filter> filters;
  for (const CanFilter& cf : options.filters) {
    can_filter k{};
    if (cf.extended) {
      k.can_id = (cf.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
      k.can_mask = (cf.mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    } else {
      k.can_id = cf.id & CAN_SFF_MASK;
      k.can_mask = (cf.mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
    filters.push_back(k);
  }
  if (!filters.empty() &&
      ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                   static_cast<socklen_t>(filters.size() * sizeof(can_filter))) < 0) {
    Fail(fd_, interface, "cannot set receive filters");
  }
  const can_err_mask_t err_mask =
      options.error_frames
          ? (CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX |
             CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED)
          : 0;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    Fail(fd_, interface, "cannot subscribe to error frames");
  }
  const int off = 0;  // never read our own frames back (PROTOCOLS.md recommendation 3)
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &off, sizeof off) < 0) {
    Fail(fd_, interface, "cannot disable own-message reception");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
    Fail(fd_, interface, "cannot bind");
  }
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

Status SocketCanBus::Send(const CanFrame& f, Deadline deadline) {
  if (f.dlc > 8 ||
      (f.extended ? f.id > CanFrame::kMaxExtendedId : f.id > CanFrame::kMaxStandardId)) {
    return {StatusCode::kInvalid, EINVAL};
  }
  if (state_.load() == CanControllerState::kBusOff) return {StatusCode::kBusOff, 0};
  const can_frame k = ToKernel(f);
  for (;;) {
    const ssize_t w = ::write(fd_, &k, sizeof k);
    if (w == static_cast<ssize_t>(sizeof k)) {
      ++stats_.sent;
      return Status::Ok();
    }
    if (w >= 0) return {StatusCode::kIoError, EIO};
    if (errno == EINTR) continue;
    // A full transmit queue: ENOBUFS on real controllers, EAGAIN on a full socket buffer.
    if (errno != EAGAIN && errno != ENOBUFS) return FromErrno(errno);
    if (deadline.Passed()) {
      ++stats_.send_timeouts;
      return {StatusCode::kTimeout, errno};
    }
    pollfd p{fd_, POLLOUT, 0};
    // ENOBUFS does not wake poll(): re-try at least every millisecond.
    const int ms = deadline.RemainingMs();
    if (::poll(&p, 1, ms < 1 ? ms : 1) < 0 && errno != EINTR) return FromErrno(errno);
  }
}

std::optional<CanControllerState> ErrorFrameState(const CanFrame& f) {
  if (!f.error) return std::nullopt;
  if (f.id & CAN_ERR_BUSOFF) return CanControllerState::kBusOff;
  if (f.id & CAN_ERR_RESTARTED) return CanControllerState::kActive;
  if ((f.id & CAN_ERR_CRTL) && f.dlc >= 2) {
    const std::uint8_t c = f.data[1];
    if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
      return CanControllerState::kPassive;
    if (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
      return CanControllerState::kWarning;
    if (c & CAN_ERR_CRTL_ACTIVE) return CanControllerState::kActive;
  }
  return std::nullopt;
}

Status SocketCanBus::OnErrorFrame(const CanFrame& f) {
  ++stats_.error_frames;
  const auto st = ErrorFrameState(f);
  if (!st) return {StatusCode::kErrorFrame, 0};
  const CanControllerState before = state_.exchange(*st);
  switch (*st) {
    case CanControllerState::kBusOff:
      if (before != CanControllerState::kBusOff) ++stats_.bus_off_events;
      return {StatusCode::kBusOff, 0};
    case CanControllerState::kPassive:
      if (before != CanControllerState::kPassive) ++stats_.passive_events;
      return {StatusCode::kBusErrorPassive, 0};
    default:
      return {StatusCode::kErrorFrame, 0};
  }
}

Status SocketCanBus::Receive(CanFrame* f, Deadline deadline) {
  for (;;) {
    can_frame k{};
    iovec iov{&k, sizeof k};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    const ssize_t r = ::recvmsg(fd_, &msg, 0);
    if (r == static_cast<ssize_t>(sizeof k)) {
      const CanFrame got = FromKernel(k);
      if (got.error) {
        *f = got;
        return OnErrorFrame(got);
      }
      // MSG_DONTROUTE: the frame was sent by a socket on this host (loopback).
      if (options_.drop_local_frames && (msg.msg_flags & MSG_DONTROUTE)) {
        ++stats_.local_dropped;
        continue;
      }
      ++stats_.received;
      *f = got;
      return Status::Ok();
    }
    if (r >= 0) continue;  // a CAN FD frame or a short read: not ours
    if (errno == EINTR) continue;
    if (errno != EAGAIN) return FromErrno(errno);
    pollfd p{fd_, POLLIN, 0};
    const int pr = ::poll(&p, 1, deadline.RemainingMs());
    if (pr < 0 && errno != EINTR) return FromErrno(errno);
    if (pr == 0) return {StatusCode::kTimeout, 0};
    if (p.revents & (POLLERR | POLLNVAL | POLLHUP)) {
      // A socket error (e.g. ENETDOWN after the interface went down).
      int err = 0;
      socklen_t len = sizeof err;
      ::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len);
      if (err != 0) return FromErrno(err);
    }
  }
}

}  // namespace exotune::device
