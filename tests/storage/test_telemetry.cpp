// The telemetry chunk codec: exact time, bounded quantisation error, NaN kept,
// saturation, bounded size, malformed blobs refused.
#include <gtest/gtest.h>

#include <exotune/storage/error.hpp>
#include <exotune/storage/telemetry.hpp>
#include <limits>
#include <random>

#include "storage_test_util.hpp"

namespace exotune::storage {
namespace {

using testing::MakeWalking;

void ExpectWithin(const TelemetrySample& a, const TelemetrySample& b) {
  const float half = 0.5001f;
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_NEAR(a.side[s].hip_rad, b.side[s].hip_rad, half * Quantisation::kAngle_rad);
    EXPECT_NEAR(a.side[s].hip_vel_rad_s, b.side[s].hip_vel_rad_s,
                half * Quantisation::kVelocity_rad_s);
    EXPECT_NEAR(a.side[s].tau_cmd_Nm, b.side[s].tau_cmd_Nm, half * Quantisation::kTorque_Nm);
    EXPECT_NEAR(a.side[s].tau_meas_Nm, b.side[s].tau_meas_Nm, half * Quantisation::kTorque_Nm);
    EXPECT_NEAR(a.side[s].power_W, b.side[s].power_W, half * Quantisation::kPower_W);
    EXPECT_NEAR(a.side[s].alpha, b.side[s].alpha, half * Quantisation::kRatio);
  }
  EXPECT_NEAR(a.beta, b.beta, half * Quantisation::kRatio);
  EXPECT_NEAR(a.loa, b.loa, half * Quantisation::kRatio);
}

TEST(TelemetryCodec, RoundTripKeepsTimeExactlyAndValuesWithinHalfAStep) {
  auto in = MakeWalking(250);
  in[10].fault = 37;
  in[11].fault = 37;
  in[12].fault = 0;
  std::vector<TelemetrySample> out;
  DecodeChunk(EncodeChunk(in), &out);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].t_us, in[i].t_us);
    EXPECT_EQ(out[i].fault, in[i].fault);
    EXPECT_EQ(out[i].heel_strike, in[i].heel_strike);
    ExpectWithin(out[i], in[i]);
  }
}

TEST(TelemetryCodec, IrregularAndBackwardTimestampsRoundTrip) {
  auto in = MakeWalking(5);
  in[1].t_us = in[0].t_us + 1;
  in[2].t_us = in[1].t_us + 10'000'000;  // a 10 s gap
  in[3].t_us = in[2].t_us - 4000;        // a clock step back
  in[4].t_us = std::numeric_limits<std::int64_t>::max() / 2;
  std::vector<TelemetrySample> out;
  DecodeChunk(EncodeChunk(in), &out);
  ASSERT_EQ(out.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(out[i].t_us, in[i].t_us);
}

TEST(TelemetryCodec, NanReadsBackAsNanAndOutOfRangeSaturates) {
  auto in = MakeWalking(3);
  in[1].side[0].tau_meas_Nm = std::nanf("");
  in[1].side[1].hip_rad = 100.0f;  // beyond +3.2767 rad
  in[2].side[1].hip_rad = -100.0f;
  std::vector<TelemetrySample> out;
  DecodeChunk(EncodeChunk(in), &out);
  EXPECT_TRUE(std::isnan(out[1].side[0].tau_meas_Nm));
  EXPECT_FALSE(std::isnan(out[0].side[0].tau_meas_Nm));
  EXPECT_FALSE(std::isnan(out[2].side[0].tau_meas_Nm));
  EXPECT_NEAR(out[1].side[1].hip_rad, 32767 * Quantisation::kAngle_rad, 1e-4);
  EXPECT_NEAR(out[2].side[1].hip_rad, -32767 * Quantisation::kAngle_rad, 1e-4);
}

TEST(TelemetryCodec, QuantisedMatchesWhatDecodeReturns) {
  const auto in = MakeWalking(50);
  std::vector<TelemetrySample> out;
  DecodeChunk(EncodeChunk(in), &out);
  for (std::size_t i = 0; i < in.size(); ++i) {
    const auto q = Quantised(in[i]);
    EXPECT_EQ(q.side[0].hip_rad, out[i].side[0].hip_rad);
    EXPECT_EQ(q.side[1].power_W, out[i].side[1].power_W);
    EXPECT_EQ(q.loa, out[i].loa);
  }
}

TEST(TelemetryCodec, IncompressibleNoiseStaysUnder34BytesPerSample) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<TelemetrySample> in(250);
  for (std::size_t i = 0; i < in.size(); ++i) {
    auto& s = in[i];
    s.t_us = static_cast<std::int64_t>(i) * 4000 + static_cast<std::int64_t>(u(rng) * 900);
    for (auto& d : s.side) {
      d.hip_rad = 3.2f * u(rng);
      d.hip_vel_rad_s = 32.0f * u(rng);
      d.tau_cmd_Nm = 32.0f * u(rng);
      d.tau_meas_Nm = 32.0f * u(rng);
      d.power_W = 650.0f * u(rng);
      d.alpha = 3.2f * u(rng);
    }
    s.beta = 3.2f * u(rng);
    s.loa = 3.2f * u(rng);
    s.fault = static_cast<std::uint16_t>(rng());
    s.heel_strike = static_cast<std::uint8_t>(rng());
  }
  const auto blob = EncodeChunk(in);
  EXPECT_LE(blob.size(), 20 + 34 * in.size());
}

TEST(TelemetryCodec, WalkingTelemetryCompressesBelowHalfTheWorstCase) {
  const auto in = MakeWalking(250);
  const auto blob = EncodeChunk(in);
  EXPECT_LT(blob.size(), 17 * in.size()) << blob.size() << " bytes";
}

TEST(TelemetryCodec, MalformedBlobsAreRefusedAsCorrupt) {
  const auto good = EncodeChunk(MakeWalking(100));
  auto kind_of = [](std::vector<std::uint8_t> b) {
    std::vector<TelemetrySample> out;
    try {
      DecodeChunk(b, &out);
    } catch (const StorageError& e) {
      return e.kind();
    }
    return ErrorKind::kInternal;  // not refused
  };
  auto truncated = good;
  truncated.resize(good.size() / 2);
  EXPECT_EQ(kind_of(truncated), ErrorKind::kCorrupt);
  auto flipped = good;
  for (std::size_t i = 20; i < flipped.size(); i += 7) flipped[i] ^= 0x5a;
  EXPECT_EQ(kind_of(flipped), ErrorKind::kCorrupt);
  auto version = good;
  version[0] = 9;
  EXPECT_EQ(kind_of(version), ErrorKind::kCorrupt);
  EXPECT_EQ(kind_of({1, 0}), ErrorKind::kCorrupt);
}

TEST(TelemetryCodec, FlippedBitInAnUncompressedChunkIsFoundByTheChecksum) {
  std::vector<TelemetrySample> in(1);  // one sample of noise: deflate cannot make it smaller
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (auto& d : in[0].side) {
    d.hip_rad = 3.0f * u(rng);
    d.hip_vel_rad_s = 30.0f * u(rng);
    d.tau_cmd_Nm = 30.0f * u(rng);
    d.tau_meas_Nm = 30.0f * u(rng);
    d.power_W = 600.0f * u(rng);
    d.alpha = 3.0f * u(rng);
  }
  in[0].beta = 3.0f * u(rng);
  in[0].loa = 3.0f * u(rng);
  in[0].fault = 0x9a5c;
  in[0].heel_strike = 0xa7;
  auto blob = EncodeChunk(in);
  ASSERT_EQ(blob[1] & 1, 0) << "expected a stored (not deflated) body";
  blob.back() ^= 0x01;
  std::vector<TelemetrySample> out;
  EXPECT_THROW(DecodeChunk(blob, &out), StorageError);
}

TEST(TelemetryCodec, EmptyAndOversizedChunksAreRefused) {
  EXPECT_THROW(EncodeChunk({}), StorageError);
  std::vector<TelemetrySample> big(65536);
  EXPECT_THROW(EncodeChunk(big), StorageError);
}

}  // namespace
}  // namespace exotune::storage
