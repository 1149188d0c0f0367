// Golden and behaviour tests of the AK80-9 MIT codec. Byte vectors are written from
// PROTOCOLS.md section 1 (layout table, scalings, special frames), not from the code.
#include "exotune/device/ak80_codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "exotune/device/can_text.hpp"

namespace exotune::device::ak80 {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const FirmwareProfile& Profile(std::string_view name) {
  const FirmwareProfile* p = FindProfile(name);
  EXPECT_NE(p, nullptr) << name;
  return p ? *p : DefaultProfile();
}

std::string Hex(const CanFrame& f) { return FormatCansend(f); }

CanFrame Frame(std::string_view cansend) {
  const ParsedCanLine r = ParseCanLine(cansend);
  EXPECT_TRUE(r.ok()) << r.error;
  return r.frame;
}

MitCommand Saturated(double torque_Nm) { return {12.5, 50.0, 500.0, 5.0, torque_Nm}; }

TEST(Ak80Codec, DefaultProfileIsAk809WithKatzScaling) {
  EXPECT_EQ(DefaultProfile().name, "ak80-9");
  EXPECT_EQ(DefaultProfile().scaling, Scaling::kKatz);
  EXPECT_EQ(FindProfile("no-such-profile"), nullptr);
}

TEST(Ak80Codec, ProfileNamesAreUnique) {
  for (std::size_t i = 0; i < kProfiles.size(); ++i) {
    for (std::size_t j = i + 1; j < kProfiles.size(); ++j) {
      EXPECT_NE(kProfiles[i].name, kProfiles[j].name);
    }
  }
}

// The issue's example: zero command with katz scaling is p=7FFF v=7FF kp=0 kd=0 t=7FF.
TEST(Ak80Codec, ZeroCommandKatzIsOneBelowMidScale) {
  const EncodeResult r = EncodeCommand(DefaultProfile(), 1, MitCommand{});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(Hex(r.frame), "001#7FFF7FF0000007FF");
  EXPECT_EQ(r.clamped, 0);
}

// PROTOCOLS.md 1.3: manual and tmcc give 0x8000, 0x800, 0x800 for the zero command.
TEST(Ak80Codec, ZeroCommandTmccIsMidScale) {
  const EncodeResult r = EncodeCommand(Profile("ak80-9-tmcc"), 1, MitCommand{});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(Hex(r.frame), "001#8000800000000800");
}

// Byte table of PROTOCOLS.md 1.3 with distinct codes p=1234 v=567 kp=89A kd=BCD t=EF0.
TEST(Ak80Codec, CommandBitLayoutMatchesTable) {
  const MitCommand c{-10.72213321126116, -16.214896214896214, 268.92551892551893,
                     3.6892551892551895, 15.621978021978023};
  const EncodeResult r = EncodeCommand(DefaultProfile(), 0x21, c);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(Hex(r.frame), "021#123456789ABCDEF0");
}

TEST(Ak80Codec, ScalingsAtMaxFollowTheirFormulas) {
  EXPECT_EQ(FloatToUint(Scaling::kKatz, 12.5, kAk80P, 16), 0xFFFFu);
  EXPECT_EQ(FloatToUint(Scaling::kTmcc, 12.5, kAk80P, 16), 0xFFFEu);
  EXPECT_EQ(FloatToUint(Scaling::kTmcc, 18.0, kAk80T, 12), 0xFFEu);
  EXPECT_EQ(FloatToUint(Scaling::kKatz, -18.0, kAk80T, 12), 0u);
  EXPECT_EQ(FloatToUint(Scaling::kTmcc, 0.0, kAk80P, 16), 0x8000u);
}

TEST(Ak80Codec, SpecialFramesAreByteExact) {
  EXPECT_EQ(Hex(*EncodeSpecial(1, Special::kEnter)), "001#FFFFFFFFFFFFFFFC");
  EXPECT_EQ(Hex(*EncodeSpecial(1, Special::kExit)), "001#FFFFFFFFFFFFFFFD");
  EXPECT_EQ(Hex(*EncodeSpecial(0x68, Special::kZero)), "068#FFFFFFFFFFFFFFFE");
  EXPECT_FALSE(EncodeSpecial(0, Special::kEnter).has_value());
  EXPECT_EQ(ClassifySpecial(Frame("001#FFFFFFFFFFFFFFFD")), Special::kExit);
  EXPECT_FALSE(ClassifySpecial(Frame("001#FFFFFFFFFFFFFFFB")).has_value());
  EXPECT_FALSE(ClassifySpecial(Frame("001#FFFFFFFFFFFFFC")).has_value());  // 7 bytes
}

// Hazard 2 of PROTOCOLS.md 1.3: with katz, everything at max and t = 17.985 N*m packs to
// FF..FD (exit). The position cap turns byte 1 into FE.
TEST(Ak80Codec, SaturatedKatzCommandIsNotTheExitFrame) {
  const EncodeResult r = EncodeCommand(DefaultProfile(), 1, Saturated(17.985));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(Hex(r.frame), "001#FFFEFFFFFFFFFFFD");
  EXPECT_FALSE(ClassifySpecial(r.frame).has_value());
}

TEST(Ak80Codec, SaturatedTmccCommandIsTwoLsbBelowTop) {
  const EncodeResult r = EncodeCommand(Profile("ak80-9-tmcc"), 1, Saturated(18.0));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(Hex(r.frame), "001#FFFEFFEFFEFFEFFE");
}

TEST(Ak80Codec, NoCommandEverEncodesToASpecialFrame) {
  for (const FirmwareProfile& p : kProfiles) {
    // Dense sweep of the dangerous corner: everything saturated, torque near the top.
    for (int i = 0; i <= 20000; ++i) {
      const double t = 17.9 + 0.2 * i / 20000.0;
      const EncodeResult r = EncodeCommand(p, 1, Saturated(t));
      ASSERT_TRUE(r.ok());
      ASSERT_FALSE(ClassifySpecial(r.frame).has_value()) << p.name << " t=" << t;
    }
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-1.2, 1.2);
    for (int i = 0; i < 100000; ++i) {
      const MitCommand c{13 * u(rng), 52 * u(rng), 520 * u(rng), 5.2 * u(rng), 19 * u(rng)};
      const EncodeResult r = EncodeCommand(p, 1, c);
      ASSERT_TRUE(r.ok());
      ASSERT_FALSE(ClassifySpecial(r.frame).has_value());
    }
  }
}

TEST(Ak80Codec, NonFiniteInputsAreRefusedBeforePacking) {
  for (int field = 0; field < 5; ++field) {
    for (const double bad : {kNaN, kInf, -kInf}) {
      MitCommand c;
      double* f[] = {&c.position_rad, &c.velocity_rad_s, &c.kp, &c.kd, &c.torque_Nm};
      *f[field] = bad;
      const EncodeResult r = EncodeCommand(DefaultProfile(), 1, c);
      EXPECT_EQ(r.error, EncodeError::kNonFinite) << "field " << field;
      EXPECT_EQ(r.frame.dlc, 0);  // nothing was packed
    }
  }
}

TEST(Ak80Codec, OutOfRangeValuesAreClampedAndReported) {
  const EncodeResult r = EncodeCommand(DefaultProfile(), 1, {20.0, -60.0, -1.0, 0.0, 30.0});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.clamped, kClampPosition | kClampVelocity | kClampKp | kClampTorque);
  int id = 0;
  MitCommand back;
  ASSERT_EQ(DecodeCommand(DefaultProfile(), r.frame, &id, &back), DecodeError::kNone);
  EXPECT_NEAR(back.position_rad, 12.5, 0.001);
  EXPECT_NEAR(back.velocity_rad_s, -50.0, 1e-9);
  EXPECT_NEAR(back.kp, 0.0, 1e-9);
  EXPECT_NEAR(back.torque_Nm, 18.0, 1e-9);
}

TEST(Ak80Codec, BadMotorIdsAreRefused) {
  EXPECT_EQ(EncodeCommand(DefaultProfile(), 0, {}).error, EncodeError::kBadMotorId);
  EXPECT_EQ(EncodeCommand(DefaultProfile(), 256, {}).error, EncodeError::kBadMotorId);
  EXPECT_TRUE(EncodeCommand(DefaultProfile(), 255, {}).ok());
}

TEST(Ak80Codec, CommandRoundTripsWithinOneLsb) {
  for (const FirmwareProfile& p : kProfiles) {
    const MitCommand c{1.234, -3.5, 42.0, 1.5, -7.25};
    const EncodeResult r = EncodeCommand(p, 3, c);
    ASSERT_TRUE(r.ok());
    int id = 0;
    MitCommand back;
    ASSERT_EQ(DecodeCommand(p, r.frame, &id, &back), DecodeError::kNone);
    EXPECT_EQ(id, 3);
    EXPECT_NEAR(back.position_rad, c.position_rad, p.position_rad.span() / 65535 * 1.01);
    EXPECT_NEAR(back.velocity_rad_s, c.velocity_rad_s, p.velocity_rad_s.span() / 4095 * 1.01);
    EXPECT_NEAR(back.kp, c.kp, p.kp.span() / 4095 * 1.01);
    EXPECT_NEAR(back.kd, c.kd, p.kd.span() / 4095 * 1.01);
    EXPECT_NEAR(back.torque_Nm, c.torque_Nm, p.torque_Nm.span() / 4095 * 1.01);
  }
}

// PROTOCOLS.md 1.4: x = code*span/(2^n-1) + min, "current" uses the torque range.
TEST(Ak80Codec, ReplyDecodesPerTable) {
  MitReply r;
  ASSERT_EQ(DecodeReply(DefaultProfile(), Frame("001#0180008008001900"), &r), DecodeError::kNone);
  EXPECT_EQ(r.motor_id, 1);
  EXPECT_NEAR(r.position_rad, 0.0001907377737087046, 1e-12);
  EXPECT_NEAR(r.velocity_rad_s, 0.012210012210012167, 1e-12);
  EXPECT_NEAR(r.torque_Nm, 0.00439560439560438, 1e-12);
  ASSERT_TRUE(r.temperature_C.has_value());
  EXPECT_EQ(*r.temperature_C, 25.0);
  EXPECT_EQ(r.error_code, 0);
}

TEST(Ak80Codec, ReplyTemperatureOffsetIsAProfileField) {
  MitReply r;
  ASSERT_EQ(DecodeReply(Profile("ak80-9-man1015"), Frame("001#0180008008001900"), &r),
            DecodeError::kNone);
  EXPECT_EQ(r.temperature_C, -15.0);
}

TEST(Ak80Codec, ReplyVelocityRangeIsAProfileField) {
  MitReply a, b;
  ASSERT_EQ(DecodeReply(DefaultProfile(), Frame("001#018000FFF8001900"), &a), DecodeError::kNone);
  ASSERT_EQ(DecodeReply(Profile("ak80-9-dfki-v2"), Frame("001#018000FFF8001900"), &b),
            DecodeError::kNone);
  EXPECT_NEAR(a.velocity_rad_s, 50.0, 1e-9);
  EXPECT_NEAR(b.velocity_rad_s, 25.64, 1e-9);
}

TEST(Ak80Codec, SixByteReplyHasNoTemperatureOrError) {
  MitReply r;
  ASSERT_EQ(DecodeReply(DefaultProfile(), Frame("002#028000800800"), &r), DecodeError::kNone);
  EXPECT_EQ(r.motor_id, 2);
  EXPECT_FALSE(r.temperature_C.has_value());
  EXPECT_FALSE(r.error_code.has_value());
  FirmwareProfile eight_only = DefaultProfile();
  eight_only.reply_length = ReplyLength::kEightOnly;
  EXPECT_EQ(DecodeReply(eight_only, Frame("002#028000800800"), &r), DecodeError::kBadLength);
}

TEST(Ak80Codec, MalformedRepliesAreRejectedWithReason) {
  MitReply r;
  const FirmwareProfile& p = DefaultProfile();
  EXPECT_EQ(DecodeReply(p, Frame("001#01800080080019"), &r), DecodeError::kBadLength);
  EXPECT_EQ(DecodeReply(p, Frame("00000001#0180008008001900"), &r), DecodeError::kExtendedId);
  EXPECT_EQ(DecodeReply(p, Frame("001#R"), &r), DecodeError::kRemoteFrame);
  EXPECT_EQ(DecodeReply(p, Frame("001#0080008008001900"), &r), DecodeError::kBadMotorId);
  EXPECT_EQ(DecodeReply(p, Frame("001#FFFFFFFFFFFFFFFC"), &r), DecodeError::kSpecialFrame);
  EXPECT_EQ(DecodeReply(p, Frame("001#0280008008001900"), &r, 1), DecodeError::kBadMotorId);
  CanFrame err = Frame("001#0180008008001900");
  err.error = true;
  EXPECT_EQ(DecodeReply(p, err, &r), DecodeError::kErrorFrame);
}

TEST(Ak80Codec, ReplyArbitrationIdRuleIsAProfileField) {
  MitReply r;
  FirmwareProfile by_id = DefaultProfile();
  by_id.reply_id = ReplyIdMatch::kMotorId;
  EXPECT_EQ(DecodeReply(by_id, Frame("001#0180008008001900"), &r), DecodeError::kNone);
  EXPECT_EQ(DecodeReply(by_id, Frame("000#0180008008001900"), &r), DecodeError::kUnexpectedId);
  FirmwareProfile fixed = DefaultProfile();
  fixed.reply_id = ReplyIdMatch::kFixed;
  fixed.reply_fixed_id = 0;
  EXPECT_EQ(DecodeReply(fixed, Frame("000#0180008008001900"), &r), DecodeError::kNone);
  EXPECT_EQ(DecodeReply(fixed, Frame("001#0180008008001900"), &r), DecodeError::kUnexpectedId);
  EXPECT_EQ(DecodeReply(DefaultProfile(), Frame("7FF#0180008008001900"), &r), DecodeError::kNone);
}

TEST(Ak80Codec, ErrorCodeListIsAProfileField) {
  EXPECT_EQ(ErrorCodeName(DefaultProfile(), 6), "phase-current unbalance");
  EXPECT_EQ(ErrorCodeName(Profile("ak80-9-man1015"), 6), "MOSFET over-temperature");
  EXPECT_EQ(ErrorCodeName(Profile("ak80-9-man1015"), 7), "motor stall");
  EXPECT_EQ(ErrorCodeName(DefaultProfile(), 7), "unknown");
  EXPECT_EQ(ErrorCodeName(DefaultProfile(), 0), "none");
}

TEST(Ak80Codec, EncodedReplyDecodesBack) {
  for (const FirmwareProfile& p : kProfiles) {
    MitReply in;
    in.motor_id = 7;
    in.position_rad = -0.75;
    in.velocity_rad_s = 3.0;
    in.torque_Nm = -4.5;
    in.temperature_C = 41.0;
    in.error_code = 1;
    const auto f = EncodeReply(p, in, 0x007);
    ASSERT_TRUE(f.has_value());
    MitReply out;
    ASSERT_EQ(DecodeReply(p, *f, &out), DecodeError::kNone);
    EXPECT_NEAR(out.position_rad, in.position_rad, 25.0 / 65535);
    EXPECT_NEAR(out.velocity_rad_s, in.velocity_rad_s, p.velocity_rad_s.span() / 4095);
    EXPECT_NEAR(out.torque_Nm, in.torque_Nm, 36.0 / 4095);
    EXPECT_EQ(out.temperature_C, 41.0);
    EXPECT_EQ(out.error_code, 1);
  }
  MitReply nan_reply;
  nan_reply.motor_id = 1;
  nan_reply.torque_Nm = kNaN;
  EXPECT_FALSE(EncodeReply(DefaultProfile(), nan_reply, 1).has_value());
}

}  // namespace
}  // namespace exotune::device::ak80
