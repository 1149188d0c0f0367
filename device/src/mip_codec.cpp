// MIP codec. Layouts and descriptors: PROTOCOLS.md 3.1-3.3 (from mip_sdk).
#include "exotune/device/mip_codec.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace exotune::device::mip {

std::uint16_t Checksum(std::span<const std::uint8_t> bytes) {
  std::uint8_t a = 0;
  std::uint8_t b = 0;
  for (const std::uint8_t byte : bytes) {
    a = static_cast<std::uint8_t>(a + byte);
    b = static_cast<std::uint8_t>(b + a);
  }
  return static_cast<std::uint16_t>((a << 8) | b);
}

std::size_t BuildPacket(std::uint8_t descriptor_set, std::span<const std::uint8_t> payload,
                        std::span<std::uint8_t> out) {
  const std::size_t total = kHeaderSize + payload.size() + kChecksumSize;
  if (payload.size() > kMaxPayload || out.size() < total) return 0;
  out[0] = kSync1;
  out[1] = kSync2;
  out[2] = descriptor_set;
  out[3] = static_cast<std::uint8_t>(payload.size());
  std::copy(payload.begin(), payload.end(), out.begin() + kHeaderSize);
  const std::uint16_t ck = Checksum(out.first(kHeaderSize + payload.size()));
  out[total - 2] = static_cast<std::uint8_t>(ck >> 8);
  out[total - 1] = static_cast<std::uint8_t>(ck & 0xFF);
  return total;
}

bool PayloadBuilder::AddField(std::uint8_t descriptor, std::span<const std::uint8_t> data) {
  const std::size_t len = data.size() + 2;
  if (len > 255 || size_ + len > kMaxPayload) return false;
  buf_[size_] = static_cast<std::uint8_t>(len);
  buf_[size_ + 1] = descriptor;
  std::copy(data.begin(), data.end(), buf_.begin() + static_cast<std::ptrdiff_t>(size_ + 2));
  size_ += len;
  return true;
}

void PutU16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}
void PutU32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
}
void PutF32(std::uint8_t* p, float v) { PutU32(p, std::bit_cast<std::uint32_t>(v)); }
void PutF64(std::uint8_t* p, double v) {
  const auto u = std::bit_cast<std::uint64_t>(v);
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(u >> (56 - 8 * i));
}
std::uint16_t GetU16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
std::uint32_t GetU32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}
float GetF32(const std::uint8_t* p) { return std::bit_cast<float>(GetU32(p)); }
double GetF64(const std::uint8_t* p) {
  std::uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u = (u << 8) | p[i];
  return std::bit_cast<double>(u);
}

namespace {

// Set 0 = shared (any set), set 1 = any command set (< 0x80).
constexpr std::array<FieldSpec, 17> kFieldSpecs = {{
    {kSensorDataSet, 0x04, "scaled_accel", "fff", "g"},
    {kSensorDataSet, 0x05, "scaled_gyro", "fff", "rad/s"},
    {kSensorDataSet, 0x06, "scaled_mag", "fff", "Gauss"},
    {kSensorDataSet, 0x0A, "comp_quaternion", "ffff", ""},
    {kSensorDataSet, 0x0C, "comp_euler", "fff", "rad"},
    {kSensorDataSet, 0x0E, "internal_timestamp", "I", "counts"},
    {kSensorDataSet, 0x12, "gps_timestamp", "dHH", "s,week,flags"},
    {kFilterDataSet, 0x03, "filter_quaternion", "ffffH", ",,,,valid"},
    {kFilterDataSet, 0x05, "filter_euler", "fffH", "rad,rad,rad,valid"},
    {kFilterDataSet, 0x0E, "filter_angular_rate", "fffH", "rad/s,,,valid"},
    {kFilterDataSet, 0x10, "filter_status", "HHH", "state,dynamics_mode,flags"},
    {kFilterDataSet, 0x11, "filter_timestamp", "dHH", "s,week,valid"},
    {kFilterDataSet, 0x1C, "filter_accel", "fffH", "m/s^2,,,valid"},
    {0, 0xD3, "gps_time", "dHH", "s,week,flags"},
    {1, kAckNackDescriptor, "ack_nack", "BB", "command,code"},
    {k3dmCommandSet, kReplyImuBaseRate, "imu_base_rate", "H", "Hz"},
    {k3dmCommandSet, kReplyFilterBaseRate, "filter_base_rate", "H", "Hz"},
}};

std::size_t TypeSize(char c) {
  switch (c) {
    case 'f':
      return 4;
    case 'd':
      return 8;
    case 'H':
      return 2;
    case 'I':
      return 4;
    case 'B':
      return 1;
    default:
      return 0;
  }
}

}  // namespace

const FieldSpec* FindFieldSpec(std::uint8_t descriptor_set, std::uint8_t descriptor) {
  for (const FieldSpec& s : kFieldSpecs) {
    const bool set_ok = s.descriptor_set == descriptor_set ||
                        (s.descriptor_set == 0 && descriptor_set >= 0x80) ||
                        (s.descriptor_set == 1 && descriptor_set < 0x80 && descriptor_set > 0);
    if (set_ok && s.descriptor == descriptor) return &s;
  }
  return nullptr;
}

std::size_t LayoutSize(std::string_view layout) {
  std::size_t n = 0;
  for (const char c : layout) n += TypeSize(c);
  return n;
}

std::size_t DecodeValues(const FieldSpec& spec, std::span<const std::uint8_t> data,
                         std::span<double> out) {
  if (data.size() != LayoutSize(spec.layout) || out.size() < spec.layout.size()) return 0;
  const std::uint8_t* p = data.data();
  std::size_t i = 0;
  for (const char c : spec.layout) {
    switch (c) {
      case 'f':
        out[i] = static_cast<double>(GetF32(p));
        break;
      case 'd':
        out[i] = GetF64(p);
        break;
      case 'H':
        out[i] = GetU16(p);
        break;
      case 'I':
        out[i] = GetU32(p);
        break;
      case 'B':
        out[i] = *p;
        break;
      default:
        return 0;
    }
    p += TypeSize(c);
    ++i;
  }
  return i;
}

std::string_view ToString(FieldError e) {
  switch (e) {
    case FieldError::kNone:
      return "ok";
    case FieldError::kNoFields:
      return "empty payload";
    case FieldError::kLengthTooShort:
      return "field length below 2";
    case FieldError::kLengthOverrun:
      return "field longer than the payload";
    case FieldError::kWrongSize:
      return "field size does not match its descriptor";
  }
  return "unknown";
}

FieldError SplitFields(const Packet& p, Fields* out, std::size_t* bad) {
  out->count = 0;
  const std::span<const std::uint8_t> pl = p.payload_span();
  if (pl.empty()) return FieldError::kNoFields;
  std::size_t pos = 0;
  while (pos < pl.size()) {
    const std::size_t idx = out->count;
    if (bad) *bad = idx;
    if (pl.size() - pos < 2) return FieldError::kLengthTooShort;
    const std::size_t len = pl[pos];
    if (len < 2) return FieldError::kLengthTooShort;
    if (len > pl.size() - pos) return FieldError::kLengthOverrun;
    FieldView v{pl[pos + 1], pl.subspan(pos + 2, len - 2)};
    if (const FieldSpec* spec = FindFieldSpec(p.descriptor_set, v.descriptor)) {
      if (v.data.size() != LayoutSize(spec->layout)) return FieldError::kWrongSize;
    }
    out->field[idx] = v;
    out->count = idx + 1;
    pos += len;
  }
  return FieldError::kNone;
}

namespace {
Vec3f GetVec3(const std::uint8_t* p) { return {GetF32(p), GetF32(p + 4), GetF32(p + 8)}; }
GpsTime GetTime(const std::uint8_t* p) { return {GetF64(p), GetU16(p + 8), GetU16(p + 10)}; }
}  // namespace

bool ExtractImuData(const Packet& p, ImuData* out) {
  if (p.descriptor_set != kSensorDataSet && p.descriptor_set != kFilterDataSet) return false;
  Fields fields;
  if (SplitFields(p, &fields) != FieldError::kNone) return false;
  ImuData d;
  const bool sensor = p.descriptor_set == kSensorDataSet;
  for (std::size_t i = 0; i < fields.count; ++i) {
    const FieldView& f = fields.field[i];
    const std::uint8_t* x = f.data.data();
    // Sizes were checked by SplitFields for every descriptor handled here.
    if (f.descriptor == 0xD3) {
      d.shared_time = GetTime(x);
    } else if (sensor) {
      switch (f.descriptor) {
        case 0x04:
          d.accel_g = GetVec3(x);
          break;
        case 0x05:
          d.gyro_rad_s = GetVec3(x);
          break;
        case 0x06:
          d.mag_gauss = GetVec3(x);
          break;
        case 0x0C:
          d.comp_euler = EulerAngles{GetF32(x), GetF32(x + 4), GetF32(x + 8), true};
          break;
        case 0x12:
          d.sensor_time = GetTime(x);
          break;
        default:
          break;
      }
    } else {
      switch (f.descriptor) {
        case 0x05:
          d.filter_euler =
              EulerAngles{GetF32(x), GetF32(x + 4), GetF32(x + 8), GetU16(x + 12) == 1};
          break;
        case 0x0E:
          d.filter_rate_rad_s = GetVec3(x);
          break;
        case 0x1C:
          d.filter_accel_mps2 = GetVec3(x);
          break;
        case 0x10:
          d.filter_status = FilterStatus{GetU16(x), GetU16(x + 2), GetU16(x + 4)};
          break;
        case 0x11:
          d.filter_time = GetTime(x);
          break;
        default:
          break;
      }
    }
  }
  *out = d;
  return true;
}

std::optional<Ack> FindAck(const Packet& p, std::uint8_t command) {
  if (p.descriptor_set >= 0x80) return std::nullopt;
  Fields fields;
  if (SplitFields(p, &fields) != FieldError::kNone) return std::nullopt;
  for (std::size_t i = 0; i < fields.count; ++i) {
    const FieldView& f = fields.field[i];
    if (f.descriptor == kAckNackDescriptor && f.data.size() == 2 && f.data[0] == command) {
      return Ack{f.data[0], f.data[1]};
    }
  }
  return std::nullopt;
}

std::string_view AckCodeName(std::uint8_t code) {
  switch (code) {
    case 0x00:
      return "ACK";
    case 0x01:
      return "unknown command";
    case 0x02:
      return "invalid checksum";
    case 0x03:
      return "invalid parameter";
    case 0x04:
      return "command failed";
    case 0x05:
      return "internal timeout";
    default:
      return "unknown NACK code";
  }
}

std::string_view ToString(Reject r) {
  switch (r) {
    case Reject::kNone:
      return "none";
    case Reject::kNoSync:
      return "no sync";
    case Reject::kTruncated:
      return "truncated packet";
    case Reject::kTimeout:
      return "packet timeout";
    case Reject::kBadChecksum:
      return "bad checksum";
    case Reject::kBadField:
      return "bad field length";
  }
  return "unknown";
}

// --- Parser -------------------------------------------------------------------------

std::size_t Parser::Feed(std::span<const std::uint8_t> bytes, std::uint64_t now_us) {
  const std::size_t n = std::min(bytes.size(), kCapacity - size_);
  std::copy_n(bytes.begin(), n, buf_.begin() + static_cast<std::ptrdiff_t>(size_));
  size_ += n;
  (void)now_us;
  return n;
}

void Parser::Reset() {
  size_ = 0;
  finished_ = false;
  waiting_ = false;
  stretch_bytes_ = 0;
  stretch_reason_ = Reject::kNone;
  stats_ = {};
}

void Parser::Drop(std::size_t n, Reject why, std::uint64_t now_us) {
  std::memmove(buf_.data(), buf_.data() + n, size_ - n);
  size_ -= n;
  waiting_ = false;
  if (stretch_bytes_ == 0) stretch_since_us_ = now_us;
  stretch_bytes_ += n;
  stretch_reason_ = std::max(stretch_reason_, why);
  stats_.skipped_bytes += n;
}

bool Parser::TakeStretch(Event* ev) {
  if (stretch_bytes_ == 0) return false;
  ev->kind = Event::Kind::kRejected;
  ev->reason = stretch_reason_;
  ev->skipped_bytes = stretch_bytes_;
  stretch_bytes_ = 0;
  stretch_reason_ = Reject::kNone;
  ++stats_.rejected_stretches;
  return true;
}

bool Parser::Poll(Event* ev, std::uint64_t now_us) {
  for (;;) {
    if (size_ == 0) {
      if (finished_ || now_us - stretch_since_us_ > timeout_us_) return TakeStretch(ev);
      return false;
    }
    // Sync search: drop one byte at a time until 75 65 (or a lone trailing 75).
    if (buf_[0] != kSync1 || (size_ >= 2 && buf_[1] != kSync2)) {
      Drop(1, Reject::kNoSync, now_us);
      continue;
    }
    const std::size_t total =
        size_ >= kHeaderSize ? kHeaderSize + buf_[3] + kChecksumSize : kMaxPacket + 1;
    if (size_ < total) {
      if (finished_) {
        // The stream ended inside this candidate: it may still hide a real packet.
        Drop(1, Reject::kTruncated, now_us);
        continue;
      }
      if (!waiting_) {
        waiting_ = true;
        waiting_since_us_ = now_us;
      } else if (now_us - waiting_since_us_ > timeout_us_) {
        ++stats_.timeouts;
        Drop(1, Reject::kTimeout, now_us);
        continue;
      }
      // A stretch before a partial packet is reported once it is old enough.
      if (now_us - stretch_since_us_ > timeout_us_) return TakeStretch(ev);
      return false;
    }
    const std::uint16_t want = Checksum({buf_.data(), total - kChecksumSize});
    const std::uint16_t got = static_cast<std::uint16_t>((buf_[total - 2] << 8) | buf_[total - 1]);
    if (want != got) {
      ++stats_.bad_checksums;
      Drop(1, Reject::kBadChecksum, now_us);
      continue;
    }
    // A framed packet. Report the stretch before it first (the packet stays buffered).
    if (TakeStretch(ev)) return true;
    Packet& p = ev->packet;
    p.descriptor_set = buf_[2];
    p.payload_len = buf_[3];
    std::copy_n(buf_.begin() + kHeaderSize, p.payload_len, p.payload.begin());
    Fields fields;
    if (SplitFields(p, &fields) != FieldError::kNone) {
      ++stats_.bad_fields;
      Drop(total, Reject::kBadField, now_us);
      continue;
    }
    std::memmove(buf_.data(), buf_.data() + total, size_ - total);
    size_ -= total;
    waiting_ = false;
    ++stats_.valid_packets;
    ev->kind = Event::Kind::kPacket;
    ev->reason = Reject::kNone;
    ev->skipped_bytes = 0;
    return true;
  }
}

// --- Commands -----------------------------------------------------------------------

namespace {
std::size_t OneField(std::uint8_t set, std::uint8_t desc, std::span<const std::uint8_t> data,
                     std::span<std::uint8_t> out) {
  PayloadBuilder b;
  if (!b.AddField(desc, data)) return 0;
  return b.BuildPacket(set, out);
}
}  // namespace

std::size_t BuildPing(std::span<std::uint8_t> out) {
  return OneField(kBaseCommandSet, 0x01, {}, out);
}
std::size_t BuildSetIdle(std::span<std::uint8_t> out) {
  return OneField(kBaseCommandSet, 0x02, {}, out);
}
std::size_t BuildResume(std::span<std::uint8_t> out) {
  return OneField(kBaseCommandSet, 0x06, {}, out);
}

std::size_t BuildMessageFormat(bool filter, std::span<const StreamEntry> entries,
                               std::span<std::uint8_t> out) {
  std::array<std::uint8_t, 253> d{};
  if (entries.size() > (d.size() - 2) / 3) return 0;
  d[0] = 0x01;  // write
  d[1] = static_cast<std::uint8_t>(entries.size());
  std::size_t n = 2;
  for (const StreamEntry& e : entries) {
    d[n] = e.descriptor;
    PutU16(&d[n + 1], e.decimation);
    n += 3;
  }
  return OneField(k3dmCommandSet, filter ? 0x0A : 0x08, {d.data(), n}, out);
}

std::size_t BuildDatastreamControl(std::uint8_t legacy_stream, bool enable,
                                   std::span<std::uint8_t> out) {
  const std::uint8_t d[3] = {0x01, legacy_stream, static_cast<std::uint8_t>(enable ? 1 : 0)};
  return OneField(k3dmCommandSet, 0x11, d, out);
}

std::size_t BuildGetBaseRate(bool filter, std::span<std::uint8_t> out) {
  return OneField(k3dmCommandSet, filter ? kCmdGetFilterBaseRate : kCmdGetImuBaseRate, {}, out);
}

std::optional<std::uint16_t> FindBaseRate(const Packet& p, bool filter) {
  if (p.descriptor_set != k3dmCommandSet) return std::nullopt;
  Fields fields;
  if (SplitFields(p, &fields) != FieldError::kNone) return std::nullopt;
  const std::uint8_t want = filter ? kReplyFilterBaseRate : kReplyImuBaseRate;
  for (std::size_t i = 0; i < fields.count; ++i) {
    const FieldView& f = fields.field[i];
    if (f.descriptor == want && f.data.size() == 2) return GetU16(f.data.data());
  }
  return std::nullopt;
}

std::uint16_t DecimationFor(std::uint16_t base_rate_hz, double rate_hz) {
  if (!(rate_hz >= 1.0) || rate_hz > double(base_rate_hz) || rate_hz != std::floor(rate_hz))
    return 0;
  const auto rate = static_cast<std::uint32_t>(rate_hz);
  if (base_rate_hz % rate != 0) return 0;
  return static_cast<std::uint16_t>(base_rate_hz / rate);
}

}  // namespace exotune::device::mip
