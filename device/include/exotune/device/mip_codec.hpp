// MicroStrain MIP (3DM-GX5) codec: packet framing, checksum, a streaming parser and
// the data fields the exoskeleton needs (PROTOCOLS.md section 3).
//
// Pure: byte spans in, values out. No I/O, no clock (times come in as arguments), no
// exceptions, no allocation (the parser's buffer is a fixed array).
// @note real-time safe; one owner per Parser (not thread-safe).
//
//   packet := 75 65 | descriptor_set | payload_len | fields... | ck_a ck_b
//   field  := field_len (includes its 2 header bytes) | field_descriptor | data
//   ck: a = b = 0; for every byte from the first sync byte through the payload:
//       a += byte; b += a (mod 256). Sent as a then b.
// Numbers are big-endian IEEE-754 / unsigned.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace exotune::device::mip {

inline constexpr std::uint8_t kSync1 = 0x75;
inline constexpr std::uint8_t kSync2 = 0x65;
inline constexpr std::size_t kHeaderSize = 4;
inline constexpr std::size_t kChecksumSize = 2;
inline constexpr std::size_t kMaxPayload = 255;
inline constexpr std::size_t kMaxPacket = kHeaderSize + kMaxPayload + kChecksumSize;  // 261
inline constexpr std::size_t kMaxFields = kMaxPayload / 2;

// Descriptor sets (mip_descriptors.h).
inline constexpr std::uint8_t kBaseCommandSet = 0x01;
inline constexpr std::uint8_t k3dmCommandSet = 0x0C;
inline constexpr std::uint8_t kSensorDataSet = 0x80;
inline constexpr std::uint8_t kFilterDataSet = 0x82;
inline constexpr std::uint8_t kAckNackDescriptor = 0xF1;

// (a << 8) | b over `bytes` (sync through payload).
std::uint16_t Checksum(std::span<const std::uint8_t> bytes);

// One framed packet (checksum verified, fields validated when it came from Parser).
struct Packet {
  std::uint8_t descriptor_set = 0;
  std::uint8_t payload_len = 0;
  std::array<std::uint8_t, kMaxPayload> payload{};
  std::span<const std::uint8_t> payload_span() const { return {payload.data(), payload_len}; }
};

// Builds a packet into `out` from a payload of whole fields (header + checksum added).
// Returns the packet size, or 0 if the payload is too long or `out` too small.
std::size_t BuildPacket(std::uint8_t descriptor_set, std::span<const std::uint8_t> payload,
                        std::span<std::uint8_t> out);

// Appends fields to a payload (for building packets in tests, the simulated IMU and the
// command sequence).
class PayloadBuilder {
 public:
  // false if it would not fit (255 bytes) or the data is longer than 253 bytes.
  bool AddField(std::uint8_t descriptor, std::span<const std::uint8_t> data);
  std::span<const std::uint8_t> bytes() const { return {buf_.data(), size_}; }
  std::size_t BuildPacket(std::uint8_t descriptor_set, std::span<std::uint8_t> out) const {
    return mip::BuildPacket(descriptor_set, bytes(), out);
  }

 private:
  std::array<std::uint8_t, kMaxPayload> buf_{};
  std::size_t size_ = 0;
};

// Big-endian writers for field data.
void PutU16(std::uint8_t* p, std::uint16_t v);
void PutU32(std::uint8_t* p, std::uint32_t v);
void PutF32(std::uint8_t* p, float v);
void PutF64(std::uint8_t* p, double v);
std::uint16_t GetU16(const std::uint8_t* p);
std::uint32_t GetU32(const std::uint8_t* p);
float GetF32(const std::uint8_t* p);
double GetF64(const std::uint8_t* p);

struct FieldView {
  std::uint8_t descriptor = 0;
  std::span<const std::uint8_t> data;
};

enum class FieldError : std::uint8_t {
  kNone,
  kNoFields,        // an empty payload
  kLengthTooShort,  // a field length below 2
  kLengthOverrun,   // a field longer than what remains (the SDK clamps; we refuse)
  kWrongSize,       // a known field whose data size is not the expected one
};
std::string_view ToString(FieldError e);

struct Fields {
  std::array<FieldView, kMaxFields> field{};
  std::size_t count = 0;
};

// Splits a payload into fields and checks every known field's size. On error `bad` (if
// given) is the index of the offending field.
FieldError SplitFields(const Packet& p, Fields* out, std::size_t* bad = nullptr);

// A known field: its name and data layout, one character per value, big-endian:
//   f float32, d float64, H uint16, I uint32, B uint8.
struct FieldSpec {
  std::uint8_t descriptor_set;  // 0: any set (shared fields 0xD0-0xD8), 1: any command set
  std::uint8_t descriptor;
  std::string_view name;
  std::string_view layout;
  std::string_view units;
};
// nullptr for an unknown field.
const FieldSpec* FindFieldSpec(std::uint8_t descriptor_set, std::uint8_t descriptor);
// Expected data size of a layout in bytes.
std::size_t LayoutSize(std::string_view layout);
// Decodes `data` per `spec.layout` into `out` (size >= layout length); returns the count,
// or 0 if the data size is wrong.
std::size_t DecodeValues(const FieldSpec& spec, std::span<const std::uint8_t> data,
                         std::span<double> out);

// Sensor (0x80) and filter (0x82) data the exoskeleton uses, from one packet. Each
// member is present only when its field was in the packet.
struct Vec3f {
  float x = 0, y = 0, z = 0;
};
struct EulerAngles {
  float roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
  bool valid = false;  // filter set: valid_flags == 1; sensor (CF) set: always true
};
struct FilterStatus {
  std::uint16_t filter_state = 0;  // 0 startup, 1 init, 2 run-solution-valid, 3 run-error
  std::uint16_t dynamics_mode = 0;
  std::uint16_t status_flags = 0;
  bool solution_valid() const { return filter_state == 2; }
};
struct GpsTime {
  double tow_s = 0;
  std::uint16_t week = 0;
  std::uint16_t valid_flags = 0;
};
struct ImuData {
  std::optional<Vec3f> accel_g;               // 0x80/0x04, g, vehicle frame
  std::optional<Vec3f> gyro_rad_s;            // 0x80/0x05
  std::optional<Vec3f> mag_gauss;             // 0x80/0x06
  std::optional<EulerAngles> comp_euler;      // 0x80/0x0C complementary filter
  std::optional<GpsTime> sensor_time;         // 0x80/0x12
  std::optional<EulerAngles> filter_euler;    // 0x82/0x05
  std::optional<Vec3f> filter_rate_rad_s;     // 0x82/0x0E
  std::optional<Vec3f> filter_accel_mps2;     // 0x82/0x1C (m/s^2, not g)
  std::optional<FilterStatus> filter_status;  // 0x82/0x10
  std::optional<GpsTime> filter_time;         // 0x82/0x11
  std::optional<GpsTime> shared_time;         // any/0xD3
};
// Fills `out` from a packet of the sensor or filter set. false if the packet is of
// another set or its fields are invalid.
bool ExtractImuData(const Packet& p, ImuData* out);

// An ACK/NACK reply field (`04 F1 <cmd> <code>`) for `command` in the packet, if any.
struct Ack {
  std::uint8_t command = 0;
  std::uint8_t code = 0;  // 0 ACK, 1 unknown command, 3 invalid parameter, 4 failed, 5 timeout
  bool ok() const { return code == 0; }
};
std::optional<Ack> FindAck(const Packet& p, std::uint8_t command);
std::string_view AckCodeName(std::uint8_t code);

// Why bytes were skipped. Ordered by how much they say: a stretch of skipped bytes is
// reported with the most telling reason found in it.
enum class Reject : std::uint8_t {
  kNone,
  kNoSync,       // bytes that are not the start of a packet
  kTruncated,    // the stream ended inside a packet
  kTimeout,      // a packet start whose rest did not arrive in time
  kBadChecksum,  // a checksum mismatch (one byte dropped, then rescanned)
  kBadField,     // checksum fine but the fields are malformed (whole packet dropped)
};
std::string_view ToString(Reject r);

struct Event {
  enum class Kind : std::uint8_t { kPacket, kRejected };
  Kind kind = Kind::kPacket;
  Packet packet;                  // kPacket
  Reject reason = Reject::kNone;  // kRejected
  std::size_t skipped_bytes = 0;  // kRejected
};

struct ParserStats {
  std::uint64_t valid_packets = 0;
  std::uint64_t rejected_stretches = 0;
  std::uint64_t bad_checksums = 0;
  std::uint64_t bad_fields = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t skipped_bytes = 0;
};

// Streaming parser (after mip_parser.c): searches for 75 65, waits for the whole packet,
// drops one byte and rescans on a bad checksum (a real packet may sit inside a false
// one), discards a partial packet after `timeout_us`, and refuses packets whose fields
// are malformed. Bytes may arrive split anywhere.
//
// Use: Feed() what was read, then Poll() until it returns false. Between valid packets,
// skipped bytes are reported as one kRejected event (before the next packet, at
// Finish(), or once the stretch is older than the timeout).
class Parser {
 public:
  static constexpr std::uint64_t kDefaultTimeoutUs = 100'000;
  static constexpr std::size_t kCapacity = 4 * kMaxPacket;

  explicit Parser(std::uint64_t timeout_us = kDefaultTimeoutUs) : timeout_us_(timeout_us) {}

  // Buffers bytes; returns how many were taken (fewer if the buffer is full: Poll, then
  // feed the rest).
  std::size_t Feed(std::span<const std::uint8_t> bytes, std::uint64_t now_us);
  // Next event, if any.
  bool Poll(Event* ev, std::uint64_t now_us);
  // The stream ended: what is buffered is reported as skipped by the next Poll()s.
  void Finish() { finished_ = true; }
  void Reset();

  const ParserStats& stats() const { return stats_; }
  std::size_t buffered() const { return size_; }

 private:
  void Drop(std::size_t n, Reject why, std::uint64_t now_us);
  bool TakeStretch(Event* ev);

  std::uint64_t timeout_us_;
  std::array<std::uint8_t, kCapacity> buf_{};
  std::size_t size_ = 0;
  bool finished_ = false;
  bool waiting_ = false;  // the head is an incomplete packet candidate
  std::uint64_t waiting_since_us_ = 0;
  std::size_t stretch_bytes_ = 0;  // skipped since the last reported stretch
  Reject stretch_reason_ = Reject::kNone;
  std::uint64_t stretch_since_us_ = 0;
  ParserStats stats_{};
};

// Commands for the GX5 start-up sequence (PROTOCOLS.md 3.3). Each writes one packet into
// `out` (>= kMaxPacket) and returns its size.
std::size_t BuildPing(std::span<std::uint8_t> out);
std::size_t BuildSetIdle(std::span<std::uint8_t> out);
std::size_t BuildResume(std::span<std::uint8_t> out);
struct StreamEntry {
  std::uint8_t descriptor;
  std::uint16_t decimation;  // base_rate / desired_rate
};
// 0x0C/0x08 (IMU) or 0x0C/0x0A (filter) message format, function 0x01 (write).
std::size_t BuildMessageFormat(bool filter, std::span<const StreamEntry> entries,
                               std::span<std::uint8_t> out);
// 0x0C/0x11, function write; legacy stream: 0x01 IMU, 0x03 filter.
std::size_t BuildDatastreamControl(std::uint8_t legacy_stream, bool enable,
                                   std::span<std::uint8_t> out);

// Base rates (mip_sdk commands_3dm.h): 0x0C/0x06 "Get IMU Data Base Rate" and 0x0C/0x0B
// "Get Filter Data Base Rate", both without parameters. The device answers in set 0x0C
// with the ACK field and a reply field, 0x83 (IMU) or 0x8A (filter), holding the base
// rate in Hz as a u16. Decimation = base rate / desired rate (PROTOCOLS.md 3.3).
inline constexpr std::uint8_t kCmdGetImuBaseRate = 0x06;
inline constexpr std::uint8_t kCmdGetFilterBaseRate = 0x0B;
inline constexpr std::uint8_t kReplyImuBaseRate = 0x83;
inline constexpr std::uint8_t kReplyFilterBaseRate = 0x8A;
std::size_t BuildGetBaseRate(bool filter, std::span<std::uint8_t> out);
// The base rate [Hz] in a reply packet (set 0x0C, field 0x83 or 0x8A of exactly 2 bytes).
std::optional<std::uint16_t> FindBaseRate(const Packet& p, bool filter);
// base_rate_hz / rate_hz when the rate is a whole number of hertz that divides the base
// rate exactly (and the result fits a u16); 0 otherwise: the device cannot deliver that
// rate, only base / n for a whole n.
std::uint16_t DecimationFor(std::uint16_t base_rate_hz, double rate_hz);

}  // namespace exotune::device::mip
