// The telemetry chunk codec (layout in telemetry.hpp).
//
// Blob layout, little-endian:
//   u8 codec (1) | u8 flags (bit 0: body deflated) | u16 n | i64 t0_us | u32 raw body size
//   | u32 CRC-32 of the raw body (a flipped bit is found whether or not it was deflated)
//   body: (n-1) zig-zag varint time deltas [us]
//         14 float channels: n int16 deltas each, as a plane of low bytes then high bytes
//         fault codes: n u16 deltas (low plane, high plane)
//         heel-strike flags: n bytes
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <exotune/storage/error.hpp>
#include <exotune/storage/telemetry.hpp>

namespace exotune::storage {
namespace {

constexpr std::size_t kHeaderBytes = 20;
constexpr std::int16_t kNanSentinel = -32768;

// Channel accessors in stored order, with their resolution.
struct Channel {
  float lsb;
  float TelemetrySample::*top = nullptr;  // beta / loa
  float SideTelemetry::*field = nullptr;  // per side
  int side = 0;
};

constexpr std::array<Channel, kFloatChannels> MakeChannels() {
  std::array<Channel, kFloatChannels> c{};
  std::size_t i = 0;
  for (int s = 0; s < 2; ++s) {
    c[i++] = {Quantisation::kAngle_rad, nullptr, &SideTelemetry::hip_rad, s};
    c[i++] = {Quantisation::kVelocity_rad_s, nullptr, &SideTelemetry::hip_vel_rad_s, s};
    c[i++] = {Quantisation::kTorque_Nm, nullptr, &SideTelemetry::tau_cmd_Nm, s};
    c[i++] = {Quantisation::kTorque_Nm, nullptr, &SideTelemetry::tau_meas_Nm, s};
    c[i++] = {Quantisation::kPower_W, nullptr, &SideTelemetry::power_W, s};
    c[i++] = {Quantisation::kRatio, nullptr, &SideTelemetry::alpha, s};
  }
  c[i++] = {Quantisation::kRatio, &TelemetrySample::beta, nullptr, 0};
  c[i++] = {Quantisation::kRatio, &TelemetrySample::loa, nullptr, 0};
  return c;
}
constexpr auto kChannels = MakeChannels();

float& Ref(TelemetrySample& s, const Channel& c) {
  return c.top ? s.*(c.top) : s.side[static_cast<std::size_t>(c.side)].*(c.field);
}
float Val(const TelemetrySample& s, const Channel& c) {
  return c.top ? s.*(c.top) : s.side[static_cast<std::size_t>(c.side)].*(c.field);
}

std::int16_t Quantise(float v, float lsb) {
  if (std::isnan(v)) return kNanSentinel;
  const float q = std::round(v / lsb);
  if (q >= 32767.0f) return 32767;
  if (q <= -32767.0f) return -32767;
  return static_cast<std::int16_t>(q);
}

float Dequantise(std::int16_t q, float lsb) {
  if (q == kNanSentinel) return std::nanf("");
  return static_cast<float>(q) * lsb;
}

void PutU16(std::vector<std::uint8_t>* b, std::uint16_t v) {
  b->push_back(static_cast<std::uint8_t>(v));
  b->push_back(static_cast<std::uint8_t>(v >> 8));
}

void PutVarint(std::vector<std::uint8_t>* b, std::uint64_t v) {
  while (v >= 0x80) {
    b->push_back(static_cast<std::uint8_t>(v | 0x80));
    v >>= 7;
  }
  b->push_back(static_cast<std::uint8_t>(v));
}

std::uint64_t ZigZag(std::int64_t v) {
  return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}
std::int64_t UnZigZag(std::uint64_t v) {
  return static_cast<std::int64_t>(v >> 1) ^ -static_cast<std::int64_t>(v & 1);
}

// Write a plane of 16-bit values as low bytes then high bytes.
void PutPlanes(std::vector<std::uint8_t>* b, const std::vector<std::uint16_t>& v) {
  for (auto x : v) b->push_back(static_cast<std::uint8_t>(x));
  for (auto x : v) b->push_back(static_cast<std::uint8_t>(x >> 8));
}

[[noreturn]] void Malformed(const char* why) {
  throw StorageError(ErrorKind::kCorrupt, std::string("telemetry chunk is malformed: ") + why);
}

struct Reader {
  std::span<const std::uint8_t> b;
  std::size_t pos = 0;
  std::uint8_t U8() {
    if (pos >= b.size()) Malformed("truncated");
    return b[pos++];
  }
  std::uint64_t Varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      const std::uint8_t x = U8();
      v |= static_cast<std::uint64_t>(x & 0x7f) << shift;
      if (!(x & 0x80)) return v;
    }
    Malformed("bad varint");
  }
  std::vector<std::uint16_t> Planes(std::size_t n) {
    if (pos + 2 * n > b.size()) Malformed("truncated");
    std::vector<std::uint16_t> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = b[pos + i];
    for (std::size_t i = 0; i < n; ++i) v[i] |= static_cast<std::uint16_t>(b[pos + n + i] << 8);
    pos += 2 * n;
    return v;
  }
};

}  // namespace

std::vector<std::uint8_t> EncodeChunk(std::span<const TelemetrySample> samples) {
  const std::size_t n = samples.size();
  if (n == 0 || n > 65535) {
    throw StorageError(ErrorKind::kInvalid, "a telemetry chunk holds 1 to 65535 samples");
  }
  std::vector<std::uint8_t> body;
  body.reserve(n * 34);
  for (std::size_t i = 1; i < n; ++i)
    PutVarint(&body, ZigZag(samples[i].t_us - samples[i - 1].t_us));
  std::vector<std::uint16_t> plane(n);
  for (const auto& c : kChannels) {
    std::int16_t prev = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::int16_t q = Quantise(Val(samples[i], c), c.lsb);
      plane[i] = static_cast<std::uint16_t>(static_cast<std::uint16_t>(q) -
                                            static_cast<std::uint16_t>(prev));
      prev = q;
    }
    PutPlanes(&body, plane);
  }
  std::uint16_t prev_fault = 0;
  for (std::size_t i = 0; i < n; ++i) {
    plane[i] = static_cast<std::uint16_t>(samples[i].fault - prev_fault);
    prev_fault = samples[i].fault;
  }
  PutPlanes(&body, plane);
  for (const auto& s : samples) body.push_back(s.heel_strike);

  std::vector<std::uint8_t> out;
  out.reserve(kHeaderBytes + body.size());
  out.push_back(kChunkCodecVersion);
  out.push_back(0);
  PutU16(&out, static_cast<std::uint16_t>(n));
  const auto t0 = static_cast<std::uint64_t>(samples.front().t_us);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(t0 >> (8 * i)));
  const auto raw = static_cast<std::uint32_t>(body.size());
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(raw >> (8 * i)));
  const auto crc =
      static_cast<std::uint32_t>(crc32(0L, body.data(), static_cast<uInt>(body.size())));
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(crc >> (8 * i)));

  uLongf zlen = compressBound(static_cast<uLong>(body.size()));
  out.resize(kHeaderBytes + zlen);
  const int rc =
      compress2(out.data() + kHeaderBytes, &zlen, body.data(), static_cast<uLong>(body.size()), 1);
  if (rc == Z_OK && zlen < body.size()) {
    out[1] = 1;
    out.resize(kHeaderBytes + zlen);
  } else {
    out.resize(kHeaderBytes);
    out.insert(out.end(), body.begin(), body.end());
  }
  return out;
}

void DecodeChunk(std::span<const std::uint8_t> blob, std::vector<TelemetrySample>* out) {
  if (blob.size() < kHeaderBytes) Malformed("shorter than its header");
  if (blob[0] != kChunkCodecVersion) Malformed("unknown codec version");
  const bool deflated = (blob[1] & 1) != 0;
  const std::size_t n = static_cast<std::size_t>(blob[2] | (blob[3] << 8));
  std::uint64_t t0 = 0;
  for (int i = 0; i < 8; ++i) t0 |= static_cast<std::uint64_t>(blob[4 + i]) << (8 * i);
  std::uint32_t raw = 0;
  for (int i = 0; i < 4; ++i) raw |= static_cast<std::uint32_t>(blob[12 + i]) << (8 * i);
  std::uint32_t crc = 0;
  for (int i = 0; i < 4; ++i) crc |= static_cast<std::uint32_t>(blob[16 + i]) << (8 * i);
  if (n == 0) Malformed("no samples");
  if (raw > n * 64u) Malformed("implausible size");

  std::vector<std::uint8_t> inflated;
  std::span<const std::uint8_t> body = blob.subspan(kHeaderBytes);
  if (deflated) {
    inflated.resize(raw);
    uLongf len = raw;
    const int rc = uncompress(inflated.data(), &len, body.data(), static_cast<uLong>(body.size()));
    if (rc != Z_OK || len != raw) Malformed("deflate stream damaged");
    body = inflated;
  } else if (body.size() != raw) {
    Malformed("size mismatch");
  }
  if (static_cast<std::uint32_t>(crc32(0L, body.data(), static_cast<uInt>(body.size()))) != crc) {
    Malformed("checksum mismatch");
  }

  Reader r{body};
  const std::size_t base = out->size();
  out->resize(base + n);
  TelemetrySample* s = out->data() + base;
  s[0].t_us = static_cast<std::int64_t>(t0);
  for (std::size_t i = 1; i < n; ++i) s[i].t_us = s[i - 1].t_us + UnZigZag(r.Varint());
  for (const auto& c : kChannels) {
    const auto plane = r.Planes(n);
    std::uint16_t prev = 0;
    for (std::size_t i = 0; i < n; ++i) {
      prev = static_cast<std::uint16_t>(prev + plane[i]);
      Ref(s[i], c) = Dequantise(static_cast<std::int16_t>(prev), c.lsb);
    }
  }
  const auto faults = r.Planes(n);
  std::uint16_t prev = 0;
  for (std::size_t i = 0; i < n; ++i) {
    prev = static_cast<std::uint16_t>(prev + faults[i]);
    s[i].fault = prev;
  }
  for (std::size_t i = 0; i < n; ++i) s[i].heel_strike = r.U8();
  if (r.pos != body.size()) Malformed("trailing bytes");
}

TelemetrySample Quantised(const TelemetrySample& s) {
  TelemetrySample q = s;
  for (const auto& c : kChannels) Ref(q, c) = Dequantise(Quantise(Val(s, c), c.lsb), c.lsb);
  return q;
}

}  // namespace exotune::storage
