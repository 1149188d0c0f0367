// T-motor AK80-9 MIT-mode ("force control") CAN codec (PROTOCOLS.md section 1).
//
// Pure functions over CanFrame values: no I/O, no allocation, no exceptions.
// @note real-time safe.
//
// Where the public sources disagree (velocity range, float->uint scaling, temperature
// offset, reply length, reply arbitration ID, error-code list) the choice is a field of
// a FirmwareProfile, never a constant: the bench decides (PROTOCOLS.md section 7).
//
// Two guarantees hold for every profile:
//  - a non-finite input is refused before anything is packed (C's fminf/fmaxf would
//    otherwise turn NaN into the range minimum, e.g. p = -12.5 rad);
//  - no command frame is ever byte-identical to a special frame (FF..FC/FD/FE): the
//    position code is capped at 0xFFFE, one LSB (0.38 mrad) below the top, so bytes 0-1
//    can never both be 0xFF. With the `katz` scaling and every field saturated, a torque
//    of about 17.985 N*m would otherwise encode to FF..FD, "exit motor mode".
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "exotune/device/can_frame.hpp"

namespace exotune::device::ak80 {

// How a physical value becomes an n-bit unsigned code (PROTOCOLS.md 1.3). The MAN108
// formula (2^n/span without a cap) overflows at exactly max and wraps to the minimum,
// so it is deliberately not offered.
enum class Scaling : std::uint8_t {
  kKatz,  // int((x-min)*(2^n-1)/span): the exact inverse of the motor's decoder (DFKI)
  kTmcc,  // x <= max - 2 LSB, then int((x-min)*2^n/span): byte-identical to TMCC
};

// What the reply's temperature byte means (PROTOCOLS.md 1.4; UNVERIFIED per firmware).
enum class TemperatureEncoding : std::uint8_t {
  kRaw,      // the byte is degC (TMCC). Reads hotter than kMinus40: the conservative choice.
  kMinus40,  // degC = byte - 40 (MAN1015 unpack_reply, T-motor support per TMCC PR #4)
};

// Which data lengths a reply may have. Older firmware sends 6 bytes (no temperature and
// no error byte); newer sends 8.
enum class ReplyLength : std::uint8_t { kSixOrEight, kSixOnly, kEightOnly };

// How the reply's arbitration ID is checked. data[0] always has to be the motor ID;
// the arbitration ID itself is UNVERIFIED ("0X00 + Drive ID" in MAN108), so by default
// it is not checked at all, as TMCC does.
enum class ReplyIdMatch : std::uint8_t {
  kAny,      // any standard ID
  kMotorId,  // the reply uses the motor's own ID
  kFixed,    // the reply uses FirmwareProfile::reply_fixed_id
};

// Which meaning the error byte's values have (PROTOCOLS.md 1.4).
enum class ErrorCodeList : std::uint8_t {
  kMan108,   // 0 none .. 6 phase-current unbalance (TMCC, MAN108)
  kMan1015,  // as kMan108 but 6 MOSFET over-temperature, 7 motor stall
};

struct Range {
  double min;
  double max;
  constexpr double span() const { return max - min; }
};

// Everything that differs between AK80-9 firmware versions, as configuration.
struct FirmwareProfile {
  std::string_view name;  // stable key used by --profile and configuration files
  std::string_view doc;   // where the numbers come from
  Range position_rad;     // output-side position range of the 16-bit field
  Range velocity_rad_s;   // output-side velocity range of the 12-bit field
  Range torque_Nm;        // torque range of the 12-bit field (also the reply's "current")
  Range kp;               // stiffness gain range [N*m/rad]
  Range kd;               // damping gain range [N*m*s/rad]
  Scaling scaling;
  TemperatureEncoding temperature;
  ReplyLength reply_length;
  ReplyIdMatch reply_id;
  std::uint32_t reply_fixed_id;  // used only with ReplyIdMatch::kFixed
  ErrorCodeList error_codes;
};

inline constexpr Range kAk80P = {-12.5, 12.5};
inline constexpr Range kAk80T = {-18.0, 18.0};
inline constexpr Range kAk80Kp = {0.0, 500.0};
inline constexpr Range kAk80Kd = {0.0, 5.0};

// The known profiles. The first one is the default.
inline constexpr std::array<FirmwareProfile, 5> kProfiles = {{
    {"ak80-9",
     "MAN108 p.50 ranges (V +-50 rad/s), katz scaling, raw temperature",
     kAk80P,
     {-50.0, 50.0},
     kAk80T,
     kAk80Kp,
     kAk80Kd,
     Scaling::kKatz,
     TemperatureEncoding::kRaw,
     ReplyLength::kSixOrEight,
     ReplyIdMatch::kAny,
     0,
     ErrorCodeList::kMan108},
    {"ak80-9-tmcc",
     "TMCC MIT_Params['AK80-9']: byte-identical to TMotorCANControl",
     kAk80P,
     {-50.0, 50.0},
     kAk80T,
     kAk80Kp,
     kAk80Kd,
     Scaling::kTmcc,
     TemperatureEncoding::kRaw,
     ReplyLength::kSixOrEight,
     ReplyIdMatch::kAny,
     0,
     ErrorCodeList::kMan108},
    {"ak80-9-man1015",
     "V1.0.15 manual copies: temperature byte - 40, error 6/7 = FET/stall",
     kAk80P,
     {-50.0, 50.0},
     kAk80T,
     kAk80Kp,
     kAk80Kd,
     Scaling::kKatz,
     TemperatureEncoding::kMinus40,
     ReplyLength::kSixOrEight,
     ReplyIdMatch::kAny,
     0,
     ErrorCodeList::kMan1015},
    {"ak80-9-dfki-v1.1",
     "DFKI AK80_9_V1p1: V +-22.5 rad/s",
     kAk80P,
     {-22.5, 22.5},
     kAk80T,
     kAk80Kp,
     kAk80Kd,
     Scaling::kKatz,
     TemperatureEncoding::kRaw,
     ReplyLength::kSixOrEight,
     ReplyIdMatch::kAny,
     0,
     ErrorCodeList::kMan108},
    {"ak80-9-dfki-v2",
     "DFKI AK80_9_V2: V +-25.64 rad/s",
     kAk80P,
     {-25.64, 25.64},
     kAk80T,
     kAk80Kp,
     kAk80Kd,
     Scaling::kKatz,
     TemperatureEncoding::kRaw,
     ReplyLength::kSixOrEight,
     ReplyIdMatch::kAny,
     0,
     ErrorCodeList::kMan108},
}};

const FirmwareProfile& DefaultProfile();
// nullptr if no profile has that name.
const FirmwareProfile* FindProfile(std::string_view name);

// Motor IDs are 1..255: the reply carries the ID in one byte, and ID 0 is avoided.
inline constexpr int kMinMotorId = 1;
inline constexpr int kMaxMotorId = 255;

// One MIT command: tau = kp*(p - p_meas) + kd*(v - v_meas) + t_ff, output side.
struct MitCommand {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double kp = 0.0;
  double kd = 0.0;
  double torque_Nm = 0.0;  // feed-forward torque
};

// Bits of EncodeResult::clamped: which fields were outside the profile's range.
enum ClampBit : std::uint8_t {
  kClampPosition = 1 << 0,
  kClampVelocity = 1 << 1,
  kClampKp = 1 << 2,
  kClampKd = 1 << 3,
  kClampTorque = 1 << 4,
};

enum class EncodeError : std::uint8_t { kNone, kNonFinite, kBadMotorId };
std::string_view ToString(EncodeError e);

struct EncodeResult {
  CanFrame frame{};  // valid only when error == kNone
  EncodeError error = EncodeError::kNone;
  std::uint8_t clamped = 0;  // ClampBit mask; values were clamped to the profile ranges
  bool ok() const { return error == EncodeError::kNone; }
};

// Packs a command into a standard-ID (= motor ID), 8-byte frame. Out-of-range values are
// clamped to the profile's ranges and reported in `clamped`; non-finite values and bad
// motor IDs are refused (no frame).
EncodeResult EncodeCommand(const FirmwareProfile& profile, int motor_id, const MitCommand& cmd);

enum class Special : std::uint8_t {
  kEnter,  // FF FF FF FF FF FF FF FC: enter motor (MIT) mode; the motor replies once
  kExit,   // ... FD: exit motor mode
  kZero,   // ... FE: set the current position as zero (the motor goes quiet ~0.5-1.5 s)
};
std::string_view ToString(Special s);  // "enter", "exit", "zero"

// nullopt for a bad motor ID.
std::optional<CanFrame> EncodeSpecial(int motor_id, Special s);
// The special frame this is (8 bytes, standard ID, FF x7 + FC/FD/FE), if any.
std::optional<Special> ClassifySpecial(const CanFrame& f);

// One reply, output side. Position and velocity wrap at the profile's range limits.
struct MitReply {
  std::uint8_t motor_id = 0;  // data[0]
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque_Nm = 0.0;                  // the "current" field, really a torque estimate (N*m)
  std::optional<double> temperature_C;     // absent in 6-byte replies
  std::optional<std::uint8_t> error_code;  // absent in 6-byte replies; 0 = none
};

enum class DecodeError : std::uint8_t {
  kNone,
  kErrorFrame,    // a SocketCAN error frame
  kRemoteFrame,   // RTR
  kExtendedId,    // MIT mode uses standard IDs only
  kBadLength,     // DLC not allowed by the profile (reply) or not 8 (command)
  kSpecialFrame,  // FF..FC/FD/FE: a host frame, not a reply or a command
  kUnexpectedId,  // arbitration ID does not match the profile's reply-ID rule
  kBadMotorId,    // data[0] is 0 (reply) or the ID is not 1..255 (command)
};
std::string_view ToString(DecodeError e);

// Decodes a reply. `expected_motor_id` > 0 is used for ReplyIdMatch::kMotorId; with 0
// the motor ID in data[0] is assumed (the bench decoder's case).
DecodeError DecodeReply(const FirmwareProfile& profile, const CanFrame& f, MitReply* out,
                        int expected_motor_id = 0);

// Decodes a command frame back to values (the motor's view: x = code*span/(2^n-1)+min).
DecodeError DecodeCommand(const FirmwareProfile& profile, const CanFrame& f, int* motor_id,
                          MitCommand* out);

// Packs a reply as the motor would (for the simulated motor and tests): DLC 8, or 6
// without temperature and error byte. Values are clamped to the profile; the
// temperature is encoded per the profile and clamped to the byte. nullopt for a bad
// motor ID or non-finite values. The arbitration ID is `can_id`.
std::optional<CanFrame> EncodeReply(const FirmwareProfile& profile, const MitReply& r,
                                    std::uint32_t can_id, int dlc = 8);

// Meaning of an MIT error byte under the profile's list; "unknown" if not listed.
std::string_view ErrorCodeName(const FirmwareProfile& profile, std::uint8_t code);

// Low-level scalings, exposed for tests and the simulated motor.
std::uint32_t FloatToUint(Scaling s, double x, Range r, int bits);  // x must be finite
double UintToFloat(std::uint32_t code, Range r, int bits);

}  // namespace exotune::device::ak80
