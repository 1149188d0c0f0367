// Golden and behaviour tests of the MIP codec and streaming parser. Vectors: the
// ping packet of mip_sdk's test_mip_format.c, and packets whose checksums were
// computed independently (a Python script, PROTOCOLS.md 3.1 formula).
#include "exotune/device/mip_codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace exotune::device::mip {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes FromHex(std::string_view hex) {
  Bytes b;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    b.push_back(static_cast<std::uint8_t>(std::stoi(std::string(hex.substr(i, 2)), nullptr, 16)));
  }
  return b;
}
std::string ToHex(std::span<const std::uint8_t> b) {
  static const char* d = "0123456789ABCDEF";
  std::string s;
  for (const auto x : b) {
    s += d[x >> 4];
    s += d[x & 15];
  }
  return s;
}
Bytes Cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

constexpr std::string_view kPing = "756501020201E0C6";
// Sensor set: accel (1, 0, -1) g, gyro (0.5, -0.25, 2) rad/s.
constexpr std::string_view kSensor =
    "7565801C0E043F80000000000000BF8000000E053F000000BE800000400000005638";
// Filter set: status (2, 1, 0), Euler (0.1, -0.2, 3.0) valid 1.
constexpr std::string_view kFilter = "75658218081000020001000010053DCCCCCDBE4CCCCD4040000000016A9C";

// Everything the parser produced for `bytes`, fed in chunks of `chunk` bytes.
std::vector<Event> ParseAll(const Bytes& bytes, std::size_t chunk = 4096) {
  Parser parser;
  std::vector<Event> out;
  Event ev;
  for (std::size_t i = 0; i < bytes.size(); i += chunk) {
    const std::size_t n = std::min(chunk, bytes.size() - i);
    std::size_t fed = 0;
    while (fed < n) {
      fed += parser.Feed({bytes.data() + i + fed, n - fed}, 0);
      while (parser.Poll(&ev, 0)) out.push_back(ev);
    }
  }
  parser.Finish();
  while (parser.Poll(&ev, 0)) out.push_back(ev);
  return out;
}

TEST(MipCodec, ChecksumMatchesSdkPingVector) {
  const Bytes ping = FromHex(kPing);
  EXPECT_EQ(Checksum({ping.data(), 6}), 0xE0C6);
  std::array<std::uint8_t, kMaxPacket> out{};
  const std::size_t n = BuildPing(out);
  EXPECT_EQ(ToHex({out.data(), n}), kPing);
}

TEST(MipCodec, StartupCommandsAreByteExact) {
  std::array<std::uint8_t, kMaxPacket> out{};
  EXPECT_EQ(ToHex({out.data(), BuildSetIdle(out)}), "756501020202E1C7");
  EXPECT_EQ(ToHex({out.data(), BuildResume(out)}), "756501020206E5CB");
  const StreamEntry imu[] = {{0x04, 1}, {0x05, 1}, {0x12, 1}};
  EXPECT_EQ(ToHex({out.data(), BuildMessageFormat(false, imu, out)}),
            "75650C0D0D0801030400010500011200012A35");
  EXPECT_EQ(ToHex({out.data(), BuildDatastreamControl(0x01, true, out)}), "75650C050511010101041A");
}

TEST(MipCodec, BuildsSensorPacketByteExact) {
  std::uint8_t accel[12], gyro[12];
  PutF32(accel, 1.0f);
  PutF32(accel + 4, 0.0f);
  PutF32(accel + 8, -1.0f);
  PutF32(gyro, 0.5f);
  PutF32(gyro + 4, -0.25f);
  PutF32(gyro + 8, 2.0f);
  PayloadBuilder b;
  ASSERT_TRUE(b.AddField(0x04, accel));
  ASSERT_TRUE(b.AddField(0x05, gyro));
  std::array<std::uint8_t, kMaxPacket> out{};
  EXPECT_EQ(ToHex({out.data(), b.BuildPacket(kSensorDataSet, out)}), kSensor);
}

TEST(MipCodec, ParsesSensorAndFilterPackets) {
  const std::vector<Event> ev = ParseAll(Cat({FromHex(kSensor), FromHex(kFilter)}));
  ASSERT_EQ(ev.size(), 2u);
  ImuData s, f;
  ASSERT_TRUE(ExtractImuData(ev[0].packet, &s));
  ASSERT_TRUE(s.accel_g && s.gyro_rad_s);
  EXPECT_EQ(s.accel_g->x, 1.0f);
  EXPECT_EQ(s.accel_g->z, -1.0f);
  EXPECT_EQ(s.gyro_rad_s->y, -0.25f);
  EXPECT_FALSE(s.filter_euler.has_value());
  ASSERT_TRUE(ExtractImuData(ev[1].packet, &f));
  ASSERT_TRUE(f.filter_euler && f.filter_status);
  EXPECT_FLOAT_EQ(f.filter_euler->roll_rad, 0.1f);
  EXPECT_FLOAT_EQ(f.filter_euler->pitch_rad, -0.2f);
  EXPECT_TRUE(f.filter_euler->valid);
  EXPECT_TRUE(f.filter_status->solution_valid());
  EXPECT_EQ(f.filter_status->dynamics_mode, 1);
}

TEST(MipCodec, SplitReadsAtEveryBoundaryGiveTheSamePackets) {
  const Bytes stream = Cat({FromHex(kSensor), FromHex(kPing), FromHex(kFilter)});
  for (std::size_t chunk = 1; chunk <= stream.size(); ++chunk) {
    const std::vector<Event> ev = ParseAll(stream, chunk);
    ASSERT_EQ(ev.size(), 3u) << "chunk " << chunk;
    for (const Event& e : ev) ASSERT_EQ(e.kind, Event::Kind::kPacket);
    EXPECT_EQ(ev[1].packet.descriptor_set, kBaseCommandSet);
  }
}

TEST(MipCodec, GarbageBeforeAPacketIsOneRejectedStretch) {
  const std::vector<Event> ev = ParseAll(Cat({FromHex("0102757500657565"), FromHex(kPing)}));
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, Event::Kind::kRejected);
  EXPECT_EQ(ev[0].skipped_bytes, 8u);
  EXPECT_EQ(ev[1].kind, Event::Kind::kPacket);
}

TEST(MipCodec, BadChecksumDropsThePacketAndKeepsTheNext) {
  Bytes bad = FromHex(kSensor);
  bad[10] ^= 0x01;
  Parser parser;
  const std::vector<Event> ev = ParseAll(Cat({bad, FromHex(kFilter)}));
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, Event::Kind::kRejected);
  EXPECT_EQ(ev[0].reason, Reject::kBadChecksum);
  EXPECT_EQ(ev[0].skipped_bytes, bad.size());
  EXPECT_EQ(ev[1].packet.descriptor_set, kFilterDataSet);
}

// A false header whose length swallows a real packet: resync by one byte finds it.
TEST(MipCodec, ResyncByOneByteFindsAPacketInsideAFalseOne) {
  const Bytes ping = FromHex(kPing);
  const Bytes stream = Cat({FromHex("75658002"), ping, FromHex("00000000")});
  const std::vector<Event> ev = ParseAll(stream);
  ASSERT_GE(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, Event::Kind::kRejected);
  EXPECT_EQ(ev[0].skipped_bytes, 4u);
  EXPECT_EQ(ev[1].kind, Event::Kind::kPacket);
  EXPECT_EQ(ev[1].packet.descriptor_set, kBaseCommandSet);
}

TEST(MipCodec, TruncatedPacketAtEndOfStreamIsRejected) {
  const Bytes s = FromHex(kSensor);
  const std::vector<Event> ev = ParseAll(Cat({FromHex(kPing), Bytes(s.begin(), s.begin() + 20)}));
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[1].kind, Event::Kind::kRejected);
  EXPECT_EQ(ev[1].reason, Reject::kTruncated);
  EXPECT_EQ(ev[1].skipped_bytes, 20u);
}

TEST(MipCodec, PartialPacketIsDiscardedAfterTheTimeout) {
  Parser parser(10'000);
  const Bytes s = FromHex(kSensor);
  Event ev;
  parser.Feed({s.data(), 12}, 0);
  EXPECT_FALSE(parser.Poll(&ev, 0));
  EXPECT_FALSE(parser.Poll(&ev, 5'000));
  EXPECT_EQ(parser.buffered(), 12u);
  EXPECT_FALSE(parser.Poll(&ev, 20'000));
  EXPECT_EQ(parser.stats().timeouts, 1u);
  EXPECT_EQ(parser.buffered(), 0u);
  const Bytes f = FromHex(kFilter);
  parser.Feed(f, 21'000);
  ASSERT_TRUE(parser.Poll(&ev, 21'000));
  EXPECT_EQ(ev.kind, Event::Kind::kRejected);
  EXPECT_EQ(ev.reason, Reject::kTimeout);
  EXPECT_EQ(ev.skipped_bytes, 12u);
  ASSERT_TRUE(parser.Poll(&ev, 21'000));
  EXPECT_EQ(ev.kind, Event::Kind::kPacket);
}

Bytes Packet(std::uint8_t set, const Bytes& payload) {
  std::array<std::uint8_t, kMaxPacket> out{};
  const std::size_t n = BuildPacket(set, payload, out);
  return Bytes(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
}

TEST(MipCodec, MalformedFieldsAreRejectedDespiteAGoodChecksum) {
  const Bytes cases[] = {
      Packet(kSensorDataSet, FromHex("0104")),                            // field length 1
      Packet(kSensorDataSet, FromHex("0F0400000000")),                    // longer than the payload
      Packet(kSensorDataSet, FromHex("0A043F8000000000000000")),          // accel with 8 bytes
      Packet(kSensorDataSet, {}),                                         // no fields
      Packet(kSensorDataSet, FromHex("0E043F80000000000000BF80000001")),  // trailing byte
  };
  for (const Bytes& c : cases) {
    const std::vector<Event> ev = ParseAll(Cat({c, FromHex(kPing)}));
    ASSERT_EQ(ev.size(), 2u) << ToHex(c);
    EXPECT_EQ(ev[0].kind, Event::Kind::kRejected);
    EXPECT_EQ(ev[0].reason, Reject::kBadField) << ToHex(c);
    EXPECT_EQ(ev[0].skipped_bytes, c.size());
    EXPECT_EQ(ev[1].kind, Event::Kind::kPacket);
  }
}

TEST(MipCodec, UnknownFieldsPassThrough) {
  const std::vector<Event> ev = ParseAll(Packet(kSensorDataSet, FromHex("0599010203")));
  ASSERT_EQ(ev.size(), 1u);
  Fields fields;
  ASSERT_EQ(SplitFields(ev[0].packet, &fields), FieldError::kNone);
  ASSERT_EQ(fields.count, 1u);
  EXPECT_EQ(fields.field[0].descriptor, 0x99);
  EXPECT_EQ(fields.field[0].data.size(), 3u);
  EXPECT_EQ(FindFieldSpec(kSensorDataSet, 0x99), nullptr);
}

TEST(MipCodec, FilterEulerValidFlagZeroIsNotValid) {
  const std::vector<Event> ev =
      ParseAll(Packet(kFilterDataSet, FromHex("10053DCCCCCDBE4CCCCD404000000000")));
  ASSERT_EQ(ev.size(), 1u);
  ImuData d;
  ASSERT_TRUE(ExtractImuData(ev[0].packet, &d));
  ASSERT_TRUE(d.filter_euler.has_value());
  EXPECT_FALSE(d.filter_euler->valid);
}

TEST(MipCodec, FindsAckAndNack) {
  const std::vector<Event> ev =
      ParseAll(Cat({FromHex("75650C0404F10800E7BA"), FromHex("75650C0404F10803EABD")}));
  ASSERT_EQ(ev.size(), 2u);
  const auto ack = FindAck(ev[0].packet, 0x08);
  ASSERT_TRUE(ack.has_value());
  EXPECT_TRUE(ack->ok());
  const auto nack = FindAck(ev[1].packet, 0x08);
  ASSERT_TRUE(nack.has_value());
  EXPECT_FALSE(nack->ok());
  EXPECT_EQ(AckCodeName(nack->code), "invalid parameter");
  EXPECT_FALSE(FindAck(ev[0].packet, 0x0A).has_value());
}

// Get Base Rate (mip_sdk commands_3dm.h: 0x0C/0x06 -> reply field 0x83, 0x0C/0x0B ->
// 0x8A, a u16 in Hz), as the device answers: ACK field and reply field in one packet.
TEST(MipCodec, GetBaseRateCommandsAndRepliesAreByteExact) {
  std::array<std::uint8_t, kMaxPacket> out{};
  EXPECT_EQ(ToHex({out.data(), BuildGetBaseRate(false, out)}), "75650C020206F0F7");
  EXPECT_EQ(ToHex({out.data(), BuildGetBaseRate(true, out)}), "75650C02020BF5FC");
  const std::vector<Event> ev = ParseAll(
      Cat({FromHex("75650C0804F10600048303E85BF5"), FromHex("75650C0804F10B00048A01F47130")}));
  ASSERT_EQ(ev.size(), 2u);
  ASSERT_EQ(ev[0].kind, Event::Kind::kPacket);
  ASSERT_TRUE(FindAck(ev[0].packet, kCmdGetImuBaseRate).has_value());
  EXPECT_EQ(FindBaseRate(ev[0].packet, false), std::optional<std::uint16_t>(1000));
  EXPECT_FALSE(FindBaseRate(ev[0].packet, true).has_value()) << "an IMU rate is not a filter rate";
  EXPECT_EQ(FindBaseRate(ev[1].packet, true), std::optional<std::uint16_t>(500));
  // A reply field of the wrong size is refused by the parser (known field, wrong size).
  const std::vector<Event> bad = ParseAll(FromHex("75650C0904F10600058303E8005D5F"));
  for (const Event& e : bad) EXPECT_EQ(e.kind, Event::Kind::kRejected);
}

TEST(MipCodec, DecimationIsTheBaseRateOverAWholeDivisorOrZero) {
  EXPECT_EQ(DecimationFor(1000, 250.0), 4);
  EXPECT_EQ(DecimationFor(500, 250.0), 2);
  EXPECT_EQ(DecimationFor(1000, 1000.0), 1);
  EXPECT_EQ(DecimationFor(1000, 1.0), 1000);
  EXPECT_EQ(DecimationFor(500, 1000.0), 0) << "the filter cannot run faster than its base rate";
  EXPECT_EQ(DecimationFor(1000, 300.0), 0) << "1000/300 is not whole: 333 Hz, not 300";
  EXPECT_EQ(DecimationFor(1000, 333.3), 0);
  EXPECT_EQ(DecimationFor(1000, 0.0), 0);
  EXPECT_EQ(DecimationFor(1000, -250.0), 0);
  EXPECT_EQ(DecimationFor(1000, std::nan("")), 0);
  EXPECT_EQ(DecimationFor(0, 250.0), 0);
}

TEST(MipCodec, DecodesValuesPerLayout) {
  const FieldSpec* spec = FindFieldSpec(kFilterDataSet, 0x10);
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->name, "filter_status");
  const Bytes data = FromHex("000200011000");
  double v[3];
  ASSERT_EQ(DecodeValues(*spec, data, v), 3u);
  EXPECT_EQ(v[0], 2.0);
  EXPECT_EQ(v[2], 4096.0);
  EXPECT_EQ(DecodeValues(*spec, FromHex("0002"), v), 0u);
  EXPECT_NE(FindFieldSpec(kSensorDataSet, 0xD3), nullptr);  // shared field in any data set
  EXPECT_EQ(FindFieldSpec(kBaseCommandSet, 0xD3), nullptr);
}

}  // namespace
}  // namespace exotune::device::mip
