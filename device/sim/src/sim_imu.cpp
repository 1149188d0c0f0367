#include "exotune/device/sim/sim_imu.hpp"

namespace exotune::device::sim {
namespace {

void Append(std::vector<std::uint8_t>* out, const mip::PayloadBuilder& b, std::uint8_t set) {
  std::array<std::uint8_t, mip::kMaxPacket> pkt{};
  const std::size_t n = b.BuildPacket(set, pkt);
  out->insert(out->end(), pkt.begin(), pkt.begin() + static_cast<std::ptrdiff_t>(n));
}

void PutVec(std::uint8_t* p, const std::array<double, 3>& v, double scale) {
  for (std::size_t i = 0; i < 3; ++i) mip::PutF32(p + 4 * i, static_cast<float>(v[i] * scale));
}

void PutTime(std::uint8_t* p, double t_s, std::uint16_t flags) {
  mip::PutF64(p, t_s);
  mip::PutU16(p + 8, 0);  // week
  mip::PutU16(p + 10, flags);
}

}  // namespace

void SimMipImu::HandleHostBytes(std::span<const std::uint8_t> in, std::vector<std::uint8_t>* out) {
  while (!in.empty()) {
    const std::size_t n = parser_.Feed(in, 0);
    in = in.subspan(n);
    mip::Event ev;
    while (parser_.Poll(&ev, 0)) {
      if (ev.kind == mip::Event::Kind::kPacket) Handle(ev.packet, out);
    }
  }
}

void SimMipImu::Reply(std::uint8_t set, std::uint8_t cmd, std::uint8_t code,
                      std::vector<std::uint8_t>* out) const {
  mip::PayloadBuilder b;
  const std::uint8_t ack[2] = {cmd, code};
  b.AddField(mip::kAckNackDescriptor, ack);
  Append(out, b, set);
}

// As the device does: the ACK field, then the reply field, in one packet.
void SimMipImu::ReplyRate(std::uint8_t cmd, std::uint8_t reply_desc, std::uint16_t rate,
                          std::vector<std::uint8_t>* out) const {
  mip::PayloadBuilder b;
  const std::uint8_t ack[2] = {cmd, 0x00};
  b.AddField(mip::kAckNackDescriptor, ack);
  std::uint8_t r[2];
  mip::PutU16(r, rate);
  b.AddField(reply_desc, r);
  Append(out, b, mip::k3dmCommandSet);
}

void SimMipImu::Handle(const mip::Packet& p, std::vector<std::uint8_t>* out) {
  mip::Fields fields;
  if (mip::SplitFields(p, &fields) != mip::FieldError::kNone) return;
  for (std::size_t i = 0; i < fields.count; ++i) {
    const mip::FieldView& f = fields.field[i];
    ++commands_seen;
    if (mute) continue;
    if (nack_command && *nack_command == f.descriptor) {
      Reply(p.descriptor_set, f.descriptor, 0x03, out);
      continue;
    }
    std::uint8_t code = 0x00;
    if (p.descriptor_set == mip::kBaseCommandSet) {
      switch (f.descriptor) {
        case 0x01:
          break;  // ping
        case 0x02:
          resumed_ = false;
          break;  // set idle
        case 0x06:
          resumed_ = true;
          break;  // resume
        default:
          code = 0x01;
          break;  // unknown command
      }
    } else if (p.descriptor_set == mip::k3dmCommandSet) {
      switch (f.descriptor) {
        case mip::kCmdGetImuBaseRate:
        case mip::kCmdGetFilterBaseRate: {
          if (!f.data.empty()) {  // takes no parameters
            code = 0x03;
            break;
          }
          const bool filter = f.descriptor == mip::kCmdGetFilterBaseRate;
          ReplyRate(f.descriptor, filter ? mip::kReplyFilterBaseRate : mip::kReplyImuBaseRate,
                    filter ? filter_base_rate_hz : imu_base_rate_hz, out);
          continue;
        }
        case 0x08:
        case 0x0A: {
          if (f.data.size() < 2 || f.data[0] != 0x01 || f.data.size() != 2u + 3u * f.data[1]) {
            code = 0x03;
            break;
          }
          auto& fmt = f.descriptor == 0x08 ? imu_format : filter_format;
          fmt.clear();
          for (std::size_t k = 0; k < f.data[1]; ++k) {
            fmt.push_back({f.data[2 + 3 * k], mip::GetU16(&f.data[3 + 3 * k])});
          }
          break;
        }
        case 0x11:
          if (f.data.size() != 3 || f.data[0] != 0x01) {
            code = 0x03;
          } else if (f.data[1] == 0x01) {
            imu_enabled_ = f.data[2] != 0;
          } else if (f.data[1] == 0x03) {
            filter_enabled_ = f.data[2] != 0;
          } else {
            code = 0x03;
          }
          break;
        default:
          code = 0x01;
          break;
      }
    } else {
      code = 0x01;
    }
    Reply(p.descriptor_set, f.descriptor, code, out);
  }
}

void SimMipImu::EncodeSensor(const ImuTruth& t, std::vector<std::uint8_t>* out) const {
  mip::PayloadBuilder b;
  std::uint8_t d[12];
  PutVec(d, t.accel_mps2, 1.0 / kStandardGravity_mps2);
  b.AddField(0x04, d);
  PutVec(d, t.gyro_rad_s, 1.0);
  b.AddField(0x05, d);
  PutTime(d, t.t_s, 0x0C);  // time initialized, TOW valid
  b.AddField(0x12, d);
  Append(out, b, mip::kSensorDataSet);
}

void SimMipImu::EncodeFilter(const ImuTruth& t, std::vector<std::uint8_t>* out) const {
  mip::PayloadBuilder b;
  std::uint8_t d[14];
  const bool valid = filter_state == 2;
  PutTime(d, t.t_s, valid ? 1 : 0);
  b.AddField(0x11, {d, 12});
  mip::PutU16(d, filter_state);
  mip::PutU16(d + 2, 1);  // dynamics mode
  mip::PutU16(d + 4, valid ? 0 : 0x1000);
  b.AddField(0x10, {d, 6});
  PutVec(d, {t.roll_rad, t.pitch_rad, t.yaw_rad}, 1.0);
  mip::PutU16(d + 12, valid ? 1 : 0);
  b.AddField(0x05, {d, 14});
  Append(out, b, mip::kFilterDataSet);
}

void SimMipImu::EncodeSample(const ImuTruth& truth, std::vector<std::uint8_t>* out) const {
  if (!resumed_) return;
  if (imu_enabled_) EncodeSensor(truth, out);
  if (filter_enabled_) EncodeFilter(truth, out);
}

void SimMipImu::EncodeSampleAlways(const ImuTruth& truth, std::vector<std::uint8_t>* out) const {
  EncodeSensor(truth, out);
  EncodeFilter(truth, out);
}

}  // namespace exotune::device::sim
