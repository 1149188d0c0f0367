// libFuzzer target: the AK80-9 decoders, the candump line parser and the encoder's
// guarantees, for every firmware profile. Any violated property traps.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "exotune/device/ak80_codec.hpp"
#include "exotune/device/can_text.hpp"

namespace ak80 = exotune::device::ak80;
using exotune::device::CanFrame;

namespace {
void Check(bool ok) {
  if (!ok) __builtin_trap();
}
bool Within(double x, ak80::Range r) { return x >= r.min - 1e-9 && x <= r.max + 1e-9; }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // 1. Text: any bytes as a candump line; a parsed frame must be well formed.
  const exotune::device::ParsedCanLine line =
      exotune::device::ParseCanLine({reinterpret_cast<const char*>(data), size});
  if (line.ok()) {
    Check(line.frame.dlc <= 8);
    Check(line.frame.extended ? line.frame.id <= CanFrame::kMaxExtendedId
                              : line.frame.id <= CanFrame::kMaxStandardId);
    Check(exotune::device::ParseCanLine(exotune::device::FormatCansend(line.frame)).frame ==
          line.frame);
  }
  if (size < 12) return 0;
  // 2. Binary: a frame from the first 12 bytes.
  CanFrame f;
  std::uint32_t id = 0;
  std::memcpy(&id, data, 4);
  f.extended = (data[4] & 1) != 0;
  f.rtr = (data[4] & 2) != 0;
  f.error = (data[4] & 4) != 0;
  f.id = id & (f.extended ? CanFrame::kMaxExtendedId : CanFrame::kMaxStandardId);
  f.dlc = static_cast<std::uint8_t>(data[5] % 9);
  std::memcpy(f.data.data(), data + 4, 8);
  for (std::size_t i = f.dlc; i < 8; ++i) f.data[i] = 0;
  for (const ak80::FirmwareProfile& p : ak80::kProfiles) {
    ak80::MitReply r;
    if (ak80::DecodeReply(p, f, &r) == ak80::DecodeError::kNone) {
      Check(f.dlc == 6 || f.dlc == 8);
      Check(!ak80::ClassifySpecial(f).has_value());
      Check(Within(r.position_rad, p.position_rad) && Within(r.velocity_rad_s, p.velocity_rad_s) &&
            Within(r.torque_Nm, p.torque_Nm));
      Check(r.temperature_C.has_value() == (f.dlc == 8));
    }
    int motor = 0;
    ak80::MitCommand c;
    if (ak80::DecodeCommand(p, f, &motor, &c) == ak80::DecodeError::kNone) {
      Check(motor >= 1 && motor <= 255);
      Check(Within(c.kp, p.kp) && Within(c.kd, p.kd));
    }
  }
  // 3. Encoder: any five doubles (NaN and inf included) never give a special frame.
  if (size >= 12 + 40) {
    ak80::MitCommand c;
    double v[5];
    std::memcpy(v, data + 12, sizeof v);
    c = {v[0], v[1], v[2], v[3], v[4]};
    const bool finite = std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) &&
                        std::isfinite(v[3]) && std::isfinite(v[4]);
    for (const ak80::FirmwareProfile& p : ak80::kProfiles) {
      const ak80::EncodeResult e = ak80::EncodeCommand(p, 1 + data[6] % 255, c);
      Check(e.ok() == finite);
      if (e.ok()) {
        Check(!ak80::ClassifySpecial(e.frame).has_value());
        int motor = 0;
        ak80::MitCommand back;
        Check(ak80::DecodeCommand(p, e.frame, &motor, &back) == ak80::DecodeError::kNone);
      }
    }
  }
  return 0;
}
