// AK80-9 MIT-mode codec. See the header for the guarantees; PROTOCOLS.md 1.3-1.4 for
// the layout.
#include "exotune/device/ak80_codec.hpp"

#include <algorithm>
#include <cmath>

namespace exotune::device::ak80 {
namespace {

constexpr int kPBits = 16;
constexpr int kVBits = 12;
constexpr int kKBits = 12;
constexpr int kTBits = 12;
// One LSB below the top of the position field: keeps bytes 0-1 from being FF FF, so no
// command can equal a special frame (header).
constexpr std::uint32_t kMaxPositionCode = 0xFFFE;

constexpr std::uint8_t kSpecialLast[] = {0xFC, 0xFD, 0xFE};

bool ValidMotorId(int id) { return id >= kMinMotorId && id <= kMaxMotorId; }

double Clamp(double x, Range r, std::uint8_t bit, std::uint8_t* clamped) {
  if (x < r.min) {
    *clamped |= bit;
    return r.min;
  }
  if (x > r.max) {
    *clamped |= bit;
    return r.max;
  }
  return x;
}

}  // namespace

const FirmwareProfile& DefaultProfile() { return kProfiles[0]; }

const FirmwareProfile* FindProfile(std::string_view name) {
  for (const auto& p : kProfiles) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::uint32_t FloatToUint(Scaling s, double x, Range r, int bits) {
  const double levels = static_cast<double>(1u << bits);
  const double span = r.span();
  double code = 0.0;
  switch (s) {
    case Scaling::kKatz:
      x = std::clamp(x, r.min, r.max);
      code = (x - r.min) * (levels - 1.0) / span;
      break;
    case Scaling::kTmcc: {
      const double ratio = levels / span;
      x = std::clamp(x, r.min, r.max - 2.0 / ratio);
      code = (x - r.min) * ratio;
      break;
    }
  }
  // Truncation toward zero, as every source does; code >= 0 after the clamp.
  const auto u = static_cast<std::uint32_t>(code);
  return std::min(u, (1u << bits) - 1u);
}

double UintToFloat(std::uint32_t code, Range r, int bits) {
  const double levels_minus_one = static_cast<double>((1u << bits) - 1u);
  return static_cast<double>(code) * r.span() / levels_minus_one + r.min;
}

std::string_view ToString(EncodeError e) {
  switch (e) {
    case EncodeError::kNone:
      return "ok";
    case EncodeError::kNonFinite:
      return "non-finite value";
    case EncodeError::kBadMotorId:
      return "motor ID outside 1..255";
  }
  return "unknown";
}

EncodeResult EncodeCommand(const FirmwareProfile& profile, int motor_id, const MitCommand& cmd) {
  EncodeResult res;
  if (!std::isfinite(cmd.position_rad) || !std::isfinite(cmd.velocity_rad_s) ||
      !std::isfinite(cmd.kp) || !std::isfinite(cmd.kd) || !std::isfinite(cmd.torque_Nm)) {
    res.error = EncodeError::kNonFinite;
    return res;
  }
  if (!ValidMotorId(motor_id)) {
    res.error = EncodeError::kBadMotorId;
    return res;
  }
  std::uint8_t clamped = 0;
  const double p = Clamp(cmd.position_rad, profile.position_rad, kClampPosition, &clamped);
  const double v = Clamp(cmd.velocity_rad_s, profile.velocity_rad_s, kClampVelocity, &clamped);
  const double kp = Clamp(cmd.kp, profile.kp, kClampKp, &clamped);
  const double kd = Clamp(cmd.kd, profile.kd, kClampKd, &clamped);
  const double t = Clamp(cmd.torque_Nm, profile.torque_Nm, kClampTorque, &clamped);

  const std::uint32_t pc =
      std::min(FloatToUint(profile.scaling, p, profile.position_rad, kPBits), kMaxPositionCode);
  const std::uint32_t vc = FloatToUint(profile.scaling, v, profile.velocity_rad_s, kVBits);
  const std::uint32_t kpc = FloatToUint(profile.scaling, kp, profile.kp, kKBits);
  const std::uint32_t kdc = FloatToUint(profile.scaling, kd, profile.kd, kKBits);
  const std::uint32_t tc = FloatToUint(profile.scaling, t, profile.torque_Nm, kTBits);

  CanFrame& f = res.frame;
  f.id = static_cast<std::uint32_t>(motor_id);
  f.dlc = 8;
  f.data[0] = static_cast<std::uint8_t>(pc >> 8);
  f.data[1] = static_cast<std::uint8_t>(pc & 0xFF);
  f.data[2] = static_cast<std::uint8_t>(vc >> 4);
  f.data[3] = static_cast<std::uint8_t>(((vc & 0xF) << 4) | (kpc >> 8));
  f.data[4] = static_cast<std::uint8_t>(kpc & 0xFF);
  f.data[5] = static_cast<std::uint8_t>(kdc >> 4);
  f.data[6] = static_cast<std::uint8_t>(((kdc & 0xF) << 4) | (tc >> 8));
  f.data[7] = static_cast<std::uint8_t>(tc & 0xFF);
  res.clamped = clamped;
  return res;
}

std::string_view ToString(Special s) {
  switch (s) {
    case Special::kEnter:
      return "enter";
    case Special::kExit:
      return "exit";
    case Special::kZero:
      return "zero";
  }
  return "unknown";
}

std::optional<CanFrame> EncodeSpecial(int motor_id, Special s) {
  if (!ValidMotorId(motor_id)) return std::nullopt;
  CanFrame f;
  f.id = static_cast<std::uint32_t>(motor_id);
  f.dlc = 8;
  f.data.fill(0xFF);
  f.data[7] = kSpecialLast[static_cast<int>(s)];
  return f;
}

std::optional<Special> ClassifySpecial(const CanFrame& f) {
  if (f.error || f.rtr || f.extended || f.dlc != 8) return std::nullopt;
  for (int i = 0; i < 7; ++i) {
    if (f.data[static_cast<std::size_t>(i)] != 0xFF) return std::nullopt;
  }
  for (int s = 0; s < 3; ++s) {
    if (f.data[7] == kSpecialLast[s]) return static_cast<Special>(s);
  }
  return std::nullopt;
}

std::string_view ToString(DecodeError e) {
  switch (e) {
    case DecodeError::kNone:
      return "ok";
    case DecodeError::kErrorFrame:
      return "error frame";
    case DecodeError::kRemoteFrame:
      return "remote (RTR) frame";
    case DecodeError::kExtendedId:
      return "extended ID (MIT mode uses standard IDs)";
    case DecodeError::kBadLength:
      return "data length not allowed by the firmware profile";
    case DecodeError::kSpecialFrame:
      return "special frame";
    case DecodeError::kUnexpectedId:
      return "arbitration ID does not match the profile";
    case DecodeError::kBadMotorId:
      return "bad motor ID";
  }
  return "unknown";
}

namespace {
DecodeError CheckCommon(const CanFrame& f) {
  if (f.error) return DecodeError::kErrorFrame;
  if (f.rtr) return DecodeError::kRemoteFrame;
  if (f.extended) return DecodeError::kExtendedId;
  if (ClassifySpecial(f)) return DecodeError::kSpecialFrame;
  return DecodeError::kNone;
}
}  // namespace

DecodeError DecodeReply(const FirmwareProfile& profile, const CanFrame& f, MitReply* out,
                        int expected_motor_id) {
  if (const DecodeError e = CheckCommon(f); e != DecodeError::kNone) return e;
  const bool len_ok = (f.dlc == 6 && profile.reply_length != ReplyLength::kEightOnly) ||
                      (f.dlc == 8 && profile.reply_length != ReplyLength::kSixOnly);
  if (!len_ok) return DecodeError::kBadLength;
  const int motor_id = f.data[0];
  if (motor_id == 0) return DecodeError::kBadMotorId;
  if (expected_motor_id > 0 && motor_id != expected_motor_id) return DecodeError::kBadMotorId;
  switch (profile.reply_id) {
    case ReplyIdMatch::kAny:
      break;
    case ReplyIdMatch::kMotorId:
      if (f.id != static_cast<std::uint32_t>(motor_id)) return DecodeError::kUnexpectedId;
      break;
    case ReplyIdMatch::kFixed:
      if (f.id != profile.reply_fixed_id) return DecodeError::kUnexpectedId;
      break;
  }
  const std::uint32_t pc = (std::uint32_t{f.data[1]} << 8) | f.data[2];
  const std::uint32_t vc = (std::uint32_t{f.data[3]} << 4) | (f.data[4] >> 4);
  const std::uint32_t ic = (std::uint32_t{f.data[4] & 0xFu} << 8) | f.data[5];
  MitReply r;
  r.motor_id = static_cast<std::uint8_t>(motor_id);
  r.position_rad = UintToFloat(pc, profile.position_rad, kPBits);
  r.velocity_rad_s = UintToFloat(vc, profile.velocity_rad_s, kVBits);
  r.torque_Nm = UintToFloat(ic, profile.torque_Nm, kTBits);
  if (f.dlc == 8) {
    const double raw = f.data[6];
    r.temperature_C = profile.temperature == TemperatureEncoding::kMinus40 ? raw - 40.0 : raw;
    r.error_code = f.data[7];
  }
  *out = r;
  return DecodeError::kNone;
}

DecodeError DecodeCommand(const FirmwareProfile& profile, const CanFrame& f, int* motor_id,
                          MitCommand* out) {
  if (const DecodeError e = CheckCommon(f); e != DecodeError::kNone) return e;
  if (f.dlc != 8) return DecodeError::kBadLength;
  if (f.id < static_cast<std::uint32_t>(kMinMotorId) ||
      f.id > static_cast<std::uint32_t>(kMaxMotorId)) {
    return DecodeError::kBadMotorId;
  }
  const std::uint32_t pc = (std::uint32_t{f.data[0]} << 8) | f.data[1];
  const std::uint32_t vc = (std::uint32_t{f.data[2]} << 4) | (f.data[3] >> 4);
  const std::uint32_t kpc = (std::uint32_t{f.data[3] & 0xFu} << 8) | f.data[4];
  const std::uint32_t kdc = (std::uint32_t{f.data[5]} << 4) | (f.data[6] >> 4);
  const std::uint32_t tc = (std::uint32_t{f.data[6] & 0xFu} << 8) | f.data[7];
  out->position_rad = UintToFloat(pc, profile.position_rad, kPBits);
  out->velocity_rad_s = UintToFloat(vc, profile.velocity_rad_s, kVBits);
  out->kp = UintToFloat(kpc, profile.kp, kKBits);
  out->kd = UintToFloat(kdc, profile.kd, kKBits);
  out->torque_Nm = UintToFloat(tc, profile.torque_Nm, kTBits);
  *motor_id = static_cast<int>(f.id);
  return DecodeError::kNone;
}

std::optional<CanFrame> EncodeReply(const FirmwareProfile& profile, const MitReply& r,
                                    std::uint32_t can_id, int dlc) {
  if (r.motor_id == 0 || (dlc != 6 && dlc != 8)) return std::nullopt;
  if (!std::isfinite(r.position_rad) || !std::isfinite(r.velocity_rad_s) ||
      !std::isfinite(r.torque_Nm)) {
    return std::nullopt;
  }
  // The motor's own encoder: katz (the exact inverse of UintToFloat).
  const std::uint32_t pc =
      FloatToUint(Scaling::kKatz, r.position_rad, profile.position_rad, kPBits);
  const std::uint32_t vc =
      FloatToUint(Scaling::kKatz, r.velocity_rad_s, profile.velocity_rad_s, kVBits);
  const std::uint32_t ic = FloatToUint(Scaling::kKatz, r.torque_Nm, profile.torque_Nm, kTBits);
  CanFrame f;
  f.id = can_id & CanFrame::kMaxStandardId;
  f.dlc = static_cast<std::uint8_t>(dlc);
  f.data[0] = r.motor_id;
  f.data[1] = static_cast<std::uint8_t>(pc >> 8);
  f.data[2] = static_cast<std::uint8_t>(pc & 0xFF);
  f.data[3] = static_cast<std::uint8_t>(vc >> 4);
  f.data[4] = static_cast<std::uint8_t>(((vc & 0xF) << 4) | (ic >> 8));
  f.data[5] = static_cast<std::uint8_t>(ic & 0xFF);
  if (dlc == 8) {
    double t = r.temperature_C.value_or(0.0);
    if (!std::isfinite(t)) return std::nullopt;
    if (profile.temperature == TemperatureEncoding::kMinus40) t += 40.0;
    f.data[6] = static_cast<std::uint8_t>(std::clamp(std::lround(t), 0L, 255L));
    f.data[7] = r.error_code.value_or(0);
  }
  return f;
}

std::string_view ErrorCodeName(const FirmwareProfile& profile, std::uint8_t code) {
  switch (code) {
    case 0:
      return "none";
    case 1:
      return "over-temperature";
    case 2:
      return "over-current";
    case 3:
      return "over-voltage";
    case 4:
      return "under-voltage";
    case 5:
      return "encoder fault";
    case 6:
      return profile.error_codes == ErrorCodeList::kMan1015 ? "MOSFET over-temperature"
                                                            : "phase-current unbalance";
    case 7:
      if (profile.error_codes == ErrorCodeList::kMan1015) return "motor stall";
      break;
    default:
      break;
  }
  return "unknown";
}

}  // namespace exotune::device::ak80
