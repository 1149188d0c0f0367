// Colours, fonts and style of the console.
//
// Palette: Okabe and Ito's colour-blind-safe set. Left is blue, right is vermillion
// (told apart under deuteranopia, protanopia and tritanopia, and in grey by their
// lightness); biological curves are black, the applied exo curves blue, the draft
// orange. Yellow is not used: it vanishes on the light background.
#pragma once

#include <cstdint>
#include <string>

namespace exotune::ui {

// ImU32 colours (0xAABBGGRR, as ImGui packs them).
namespace color {
constexpr std::uint32_t Rgb(std::uint32_t rgb, std::uint32_t a = 255) {
  return (a << 24) | ((rgb & 0xFF) << 16) | (rgb & 0xFF00) | ((rgb >> 16) & 0xFF);
}
inline constexpr std::uint32_t kBlack = Rgb(0x000000);
inline constexpr std::uint32_t kOrange = Rgb(0xE69F00);
inline constexpr std::uint32_t kSkyBlue = Rgb(0x56B4E9);
inline constexpr std::uint32_t kBluishGreen = Rgb(0x009E73);
inline constexpr std::uint32_t kBlue = Rgb(0x0072B2);
inline constexpr std::uint32_t kVermillion = Rgb(0xD55E00);
inline constexpr std::uint32_t kReddishPurple = Rgb(0xCC79A7);
inline constexpr std::uint32_t kGrey = Rgb(0x6E6E6E);

inline constexpr std::uint32_t kLeft = kBlue;
inline constexpr std::uint32_t kRight = kVermillion;
inline constexpr std::uint32_t kLeftMeasured = kSkyBlue;
inline constexpr std::uint32_t kRightMeasured = kOrange;
inline constexpr std::uint32_t kBio = Rgb(0x222222);
inline constexpr std::uint32_t kApplied = kBlue;
inline constexpr std::uint32_t kDraft = kOrange;
// States.
inline constexpr std::uint32_t kOk = kBluishGreen;
inline constexpr std::uint32_t kFault = Rgb(0xC0392B);
inline constexpr std::uint32_t kStop = Rgb(0xC62828);
inline constexpr std::uint32_t kWarn = Rgb(0xB35C00);
inline constexpr std::uint32_t kDraftRow = Rgb(0xFFE9C2);  // background of a changed row
inline constexpr std::uint32_t kSimBadge = Rgb(0x8A5A00);
}  // namespace color

// The console's background. Windows draw no background of their own (llvmpipe pays for
// every filled pixel: full-screen window fills cost more than everything else on a
// software renderer); the backend clears the frame to this colour instead.
inline constexpr float kBackgroundRgb[3] = {0.965f, 0.965f, 0.960f};

enum class FontRole { kBody, kBold, kLarge, kMono };

struct FontStatus {
  bool loaded = false;  // false: the built-in ProggyClean is used
  std::string message;  // what was loaded or why not
};

// Load DejaVu Sans (fonts-dejavu-core) at `scale` into the current context's atlas,
// replacing what is there; falls back to ImGui's built-in font with a message when
// the files are missing (the Debian build of ImGui aborts on a missing TTF, so the
// files are checked first). The backend must rebuild its font texture afterwards.
FontStatus LoadFonts(float scale);
// The font for a role (the default font if not loaded).
struct ImFont* Font(FontRole role);

// The console's style: light, flat, clear focus, sizes scaled by `scale`.
void ApplyStyle(float scale);

}  // namespace exotune::ui
