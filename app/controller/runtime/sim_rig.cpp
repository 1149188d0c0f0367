#include "runtime/sim_rig.hpp"

#include <cmath>

namespace exotune::runtime {
namespace {

constexpr int kMaxFramesPerPass = 64;  // a pass never spins on a flooded bus

}  // namespace

SimRig::SimRig(SimExoskeleton* world, device::CanBus* wire,
               std::array<device::sim::PtyWire*, 3> imus,
               const device::ak80::FirmwareProfile& profile, std::array<int, 2> motor_ids)
    : world_(world), wire_(wire), imus_(imus), profile_(&profile), motor_ids_(motor_ids) {}

void SimRig::Note(const device::CanFrame& f, double t_s) {
  for (std::size_t m = 0; m < 2; ++m) {
    if (f.id != std::uint32_t(motor_ids_[m]) || f.extended) continue;
    SimRigStats::Motor& s = stats_.motor[m];
    if (const auto sp = device::ak80::ClassifySpecial(f)) {
      if (*sp == device::ak80::Special::kEnter) ++s.enter;
      if (*sp == device::ak80::Special::kExit) ++s.exit;
      if (*sp == device::ak80::Special::kZero) ++s.zero;
      return;
    }
    int id = 0;
    device::ak80::MitCommand c;
    if (device::ak80::DecodeCommand(*profile_, f, &id, &c) != device::ak80::DecodeError::kNone)
      return;
    ++s.commands;
    s.last_torque_Nm = c.torque_Nm;
    s.last_command_s = t_s;
    s.max_abs_torque_Nm = std::fmax(s.max_abs_torque_Nm, std::fabs(c.torque_Nm));
  }
}

void SimRig::Pump(std::uint64_t now_us) {
  // The wearer's clock (the scenario's times, the candump's) starts at the host's first
  // CAN frame, when its loop activates the motors: a scenario's faults fall at the same
  // point of a session however long the host's start-up took. Until then the GX5s answer
  // the start-up commands but do not stream.
  const double t_s = started_ ? double(now_us - t0_us_) * 1e-6 : 0.0;
  device::CanBus* host = world_->host_can();
  const auto now = device::Deadline::Now();

  // The host's frames to the simulated motors.
  for (int i = 0; i < kMaxFramesPerPass; ++i) {
    device::CanFrame f;
    const device::Status st = wire_->Receive(&f, now);
    if (st.code == device::StatusCode::kTimeout) break;
    if (!st.ok() || f.error) {
      ++stats_.wire_errors;
      if (!st.ok() && st.code != device::StatusCode::kErrorFrame &&
          st.code != device::StatusCode::kBusErrorPassive && st.code != device::StatusCode::kBusOff)
        break;  // the wire itself failed (interface down): try again next pass
      continue;
    }
    if (!started_) {
      started_ = true;
      t0_us_ = now_us;
    }
    Note(f, t_s);
    if (observer_) observer_(f, true, t_s);
    if (host->Send(f, now).ok()) ++stats_.frames_to_motors;
  }
  // The host's bytes to the simulated GX5s (commands of the start-up sequence).
  std::array<std::uint8_t, 512> buf;
  for (std::size_t i = 0; i < 3; ++i) {
    if (imus_[i]->hung_up()) continue;
    std::size_t n = 0;
    while (imus_[i]->Read(buf, &n, now).ok() && n > 0) {
      stats_.imu_bytes_from_host[i] += n;
      world_->imu_port(int(i))->Write({buf.data(), n}, now);
    }
  }

  if (!started_) {  // the start-up commands' replies only: nothing streams yet
    ImusToHost();
    return;
  }
  world_->Advance(now_us);

  // The motors' replies onto the wire. The simulator's controller error frames stand
  // for the kernel's and are not forwarded (the wire has its own kernel).
  for (int i = 0; i < kMaxFramesPerPass; ++i) {
    device::CanFrame f;
    const device::Status st = host->Receive(&f, now);
    if (st.code == device::StatusCode::kTimeout) break;
    if (f.error || !st.ok()) continue;
    if (observer_) observer_(f, false, t_s);
    if (wire_->Send(f, device::Deadline::In(std::chrono::milliseconds(1))).ok()) {
      ++stats_.frames_from_motors;
    } else {
      ++stats_.wire_send_failures;
    }
  }
  ImusToHost();
}

void SimRig::ImusToHost() {
  // The GX5s' samples and replies onto their ttys.
  std::array<std::uint8_t, 512> buf;
  const auto now = device::Deadline::Now();
  for (std::size_t i = 0; i < 3; ++i) {
    device::sim::PtyWire& tty = *imus_[i];
    std::vector<std::uint8_t>& pending = pending_[i];
    while (!tty.hung_up()) {
      if (pending.empty()) {
        std::size_t n = 0;
        const device::Status st = world_->imu_port(int(i))->Read(buf, &n, now);
        if (st.code == device::StatusCode::kClosed) {  // imu_lost: unplug it for real
          tty.HangUp();
          stats_.imu_hung_up[i] = true;
          break;
        }
        if (!st.ok() || n == 0) break;
        pending.assign(buf.begin(), buf.begin() + std::ptrdiff_t(n));
      }
      std::size_t written = 0;
      const device::Status ws = tty.WriteSome(pending, &written);
      stats_.imu_bytes_to_host[i] += written;
      pending.erase(pending.begin(), pending.begin() + std::ptrdiff_t(written));
      if (!ws.ok() || !pending.empty()) break;  // the tty is full: the rest next pass
    }
  }
}

}  // namespace exotune::runtime
