#include "exotune/device/mip_stream.hpp"

#include <cstdio>

namespace exotune::device {

std::uint64_t MipStream::NowUs() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch())
          .count());
}

Status MipStream::Pump(Deadline deadline) {
  const std::size_t room = mip::Parser::kCapacity - parser_.buffered();
  if (room == 0) return Status::Ok();  // drain with Next() first
  std::size_t n = 0;
  const Status s = port_->Read({buf_.data(), std::min(room, buf_.size())}, &n, deadline);
  if (n > 0) parser_.Feed({buf_.data(), n}, NowUs());
  return s;
}

bool MipStream::Next(mip::Event* ev) { return parser_.Poll(ev, NowUs()); }

Status MipStream::Command(std::span<const std::uint8_t> packet, std::uint8_t descriptor_set,
                          std::uint8_t command, Deadline deadline, mip::Ack* ack,
                          mip::Packet* reply) {
  if (const Status s = port_->Write(packet, deadline); !s.ok()) return s;
  mip::Event ev;
  for (;;) {
    while (Next(&ev)) {
      if (ev.kind != mip::Event::Kind::kPacket) continue;
      if (ev.packet.descriptor_set == descriptor_set) {
        if (const auto a = mip::FindAck(ev.packet, command)) {
          if (ack) *ack = *a;
          if (reply) *reply = ev.packet;
          return a->ok() ? Status::Ok() : Status{StatusCode::kNack, 0};
        }
      }
      ++dropped_;
    }
    if (deadline.Passed()) return {StatusCode::kTimeout, 0};
    const Status s = Pump(deadline);
    if (!s.ok() && s.code != StatusCode::kTimeout) return s;
  }
}

Status ConfigureGx5(MipStream& stream, const Gx5StreamConfig& config,
                    std::chrono::milliseconds per_command, std::string* failed_step,
                    Gx5StartupInfo* info) {
  std::array<std::uint8_t, mip::kMaxPacket> pkt{};
  Gx5StartupInfo got;
  struct Step {
    const char* name;
    std::size_t size;
    std::uint8_t set;
    std::uint8_t cmd;
  };
  mip::Packet reply;
  auto run = [&](const Step& st) {
    if (st.size == 0) {
      if (failed_step) *failed_step = std::string(st.name) + " (could not build the packet)";
      return Status{StatusCode::kInvalid, 0};
    }
    const Status s = stream.Command({pkt.data(), st.size}, st.set, st.cmd,
                                    Deadline::In(per_command), nullptr, &reply);
    if (!s.ok() && failed_step) *failed_step = st.name;
    return s;
  };
  // A base rate, and the decimation that gives the sample rate from it.
  auto base_rate = [&](bool filter, std::uint16_t* base, std::uint16_t* decimation) {
    const char* name = filter ? "get filter base rate" : "get IMU base rate";
    Status s = run({name, mip::BuildGetBaseRate(filter, pkt), mip::k3dmCommandSet,
                    filter ? mip::kCmdGetFilterBaseRate : mip::kCmdGetImuBaseRate});
    if (!s.ok()) return s;
    const auto rate = mip::FindBaseRate(reply, filter);
    if (!rate) {
      if (failed_step) *failed_step = std::string(name) + " (acknowledged without a rate)";
      return Status{StatusCode::kInvalid, 0};
    }
    *base = *rate;
    *decimation = mip::DecimationFor(*rate, config.sample_rate_hz);
    if (*decimation == 0) {
      if (failed_step) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "%s (the %s base rate, %u Hz, is not a whole multiple of the %g Hz "
                      "sample rate)",
                      name, filter ? "filter" : "IMU", unsigned(*rate), config.sample_rate_hz);
        *failed_step = buf;
      }
      return Status{StatusCode::kInvalid, 0};
    }
    return Status::Ok();
  };
  Status s;
  if (!(s = run({"ping", mip::BuildPing(pkt), mip::kBaseCommandSet, 0x01})).ok()) return s;
  if (!(s = run({"set idle", mip::BuildSetIdle(pkt), mip::kBaseCommandSet, 0x02})).ok()) return s;
  std::vector<mip::StreamEntry> imu = config.imu, filter = config.filter;
  if (config.sample_rate_hz > 0.0) {
    if (!(s = base_rate(false, &got.imu_base_rate_hz, &got.imu_decimation)).ok()) return s;
    if (!(s = base_rate(true, &got.filter_base_rate_hz, &got.filter_decimation)).ok()) return s;
    for (auto& e : imu) e.decimation = got.imu_decimation;
    for (auto& e : filter) e.decimation = got.filter_decimation;
  } else {
    got.imu_decimation = imu.empty() ? 0 : imu.front().decimation;
    got.filter_decimation = filter.empty() ? 0 : filter.front().decimation;
  }
  if (info) *info = got;
  if (!(s = run({"IMU message format", mip::BuildMessageFormat(false, imu, pkt),
                 mip::k3dmCommandSet, 0x08}))
           .ok()) {
    return s;
  }
  if (!(s = run({"filter message format", mip::BuildMessageFormat(true, filter, pkt),
                 mip::k3dmCommandSet, 0x0A}))
           .ok()) {
    return s;
  }
  if (!(s = run({"enable IMU stream", mip::BuildDatastreamControl(0x01, true, pkt),
                 mip::k3dmCommandSet, 0x11}))
           .ok()) {
    return s;
  }
  if (!(s = run({"enable filter stream", mip::BuildDatastreamControl(0x03, true, pkt),
                 mip::k3dmCommandSet, 0x11}))
           .ok()) {
    return s;
  }
  return run({"resume", mip::BuildResume(pkt), mip::kBaseCommandSet, 0x06});
}

}  // namespace exotune::device
