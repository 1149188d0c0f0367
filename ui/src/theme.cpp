#include <imgui.h>

#include <array>
#include <cstdlib>
#include <exotune/ui/theme.hpp>
#include <filesystem>

namespace exotune::ui {
namespace {

std::array<ImFont*, 4> g_fonts{};

// Latin-1, Greek (α, β, Δ, λ, σ), dashes, ellipsis, arrows, minus, check marks.
const ImWchar kRanges[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2013, 0x2014, 0x2022, 0x2026, 0x2190,
                           0x2193, 0x2212, 0x2212, 0x2713, 0x2717, 0x25B2, 0x25BC, 0};

std::string FindFontDir() {
  if (const char* env = std::getenv("EXOTUNE_FONT_DIR"); env && *env) return env;
  for (const char* d : {"/usr/share/fonts/truetype/dejavu", "/usr/share/fonts/dejavu",
                        "/usr/local/share/fonts/dejavu"}) {
    if (std::filesystem::exists(std::string(d) + "/DejaVuSans.ttf")) return d;
  }
  return {};
}

}  // namespace

FontStatus LoadFonts(float scale) {
  ImGuiIO& io = ImGui::GetIO();
  io.Fonts->Clear();
  g_fonts = {};
  FontStatus st;
  const std::string dir = FindFontDir();
  const std::string files[4] = {dir + "/DejaVuSans.ttf", dir + "/DejaVuSans-Bold.ttf",
                                dir + "/DejaVuSans-Bold.ttf", dir + "/DejaVuSansMono.ttf"};
  const float sizes[4] = {15.0f, 15.0f, 30.0f, 14.0f};
  bool all = !dir.empty();
  for (const auto& f : files) all = all && std::filesystem::exists(f);
  if (all) {
    ImFontConfig cfg;
    cfg.OversampleH = 2;
    cfg.OversampleV = 1;
    cfg.PixelSnapH = true;
    for (int i = 0; i < 4; ++i) {
      g_fonts[static_cast<std::size_t>(i)] =
          io.Fonts->AddFontFromFileTTF(files[i].c_str(), sizes[i] * scale, &cfg, kRanges);
    }
    st.loaded = true;
    st.message = "DejaVu Sans from " + dir;
  } else {
    ImFontConfig cfg;
    cfg.SizePixels = 13.0f * scale;
    ImFont* f = io.Fonts->AddFontDefault(&cfg);
    g_fonts = {f, f, f, f};
    st.message = dir.empty()
                     ? "DejaVu fonts not found (install fonts-dejavu-core): using the "
                       "built-in font"
                     : "DejaVu font files incomplete in " + dir + ": using the built-in font";
  }
  io.Fonts->Build();
  return st;
}

ImFont* Font(FontRole role) {
  ImFont* f = g_fonts[static_cast<std::size_t>(role)];
  return f ? f : ImGui::GetFont();
}

void ApplyStyle(float scale) {
  ImGuiStyle style;
  ImGui::StyleColorsLight(&style);
  style.WindowRounding = 4.0f;
  style.ChildRounding = 3.0f;
  style.FrameRounding = 3.0f;
  style.GrabRounding = 3.0f;
  style.PopupRounding = 3.0f;
  style.TabRounding = 3.0f;
  style.WindowBorderSize = 1.0f;
  style.FrameBorderSize = 1.0f;
  style.WindowPadding = ImVec2(8, 6);
  style.FramePadding = ImVec2(6, 3);
  style.ItemSpacing = ImVec2(6, 4);
  style.CellPadding = ImVec2(4, 2);
  style.ScrollbarSize = 12.0f;
  style.GrabMinSize = 10.0f;
  style.WindowTitleAlign = ImVec2(0.0f, 0.5f);
  ImVec4* c = style.Colors;
  // Transparent: the frame is cleared to kBackgroundRgb (see theme.hpp).
  c[ImGuiCol_WindowBg] = ImVec4(kBackgroundRgb[0], kBackgroundRgb[1], kBackgroundRgb[2], 0.0f);
  c[ImGuiCol_ChildBg] = ImVec4(1, 1, 1, 0);
  c[ImGuiCol_PopupBg] = ImVec4(1, 1, 1, 0.98f);
  c[ImGuiCol_Border] = ImVec4(0.72f, 0.72f, 0.72f, 1.0f);
  c[ImGuiCol_TitleBg] = ImVec4(0.86f, 0.88f, 0.90f, 1.0f);
  c[ImGuiCol_TitleBgActive] = ImVec4(0.86f, 0.88f, 0.90f, 1.0f);
  c[ImGuiCol_TitleBgCollapsed] = ImVec4(0.86f, 0.88f, 0.90f, 1.0f);
  c[ImGuiCol_FrameBg] = ImVec4(1, 1, 1, 1);
  c[ImGuiCol_FrameBgHovered] = ImVec4(0.90f, 0.94f, 0.98f, 1);
  c[ImGuiCol_FrameBgActive] = ImVec4(0.84f, 0.91f, 0.97f, 1);
  c[ImGuiCol_Button] = ImVec4(0.88f, 0.90f, 0.93f, 1);
  c[ImGuiCol_ButtonHovered] = ImVec4(0.78f, 0.86f, 0.94f, 1);
  c[ImGuiCol_ButtonActive] = ImVec4(0.66f, 0.79f, 0.92f, 1);
  c[ImGuiCol_Header] = ImVec4(0.86f, 0.89f, 0.93f, 1);
  c[ImGuiCol_HeaderHovered] = ImVec4(0.80f, 0.86f, 0.93f, 1);
  c[ImGuiCol_HeaderActive] = ImVec4(0.72f, 0.82f, 0.92f, 1);
  c[ImGuiCol_SliderGrab] = ImVec4(0.0f, 0.447f, 0.698f, 0.85f);  // Okabe-Ito blue
  c[ImGuiCol_SliderGrabActive] = ImVec4(0.0f, 0.447f, 0.698f, 1.0f);
  c[ImGuiCol_CheckMark] = ImVec4(0.0f, 0.447f, 0.698f, 1.0f);
  c[ImGuiCol_Tab] = ImVec4(0.86f, 0.88f, 0.90f, 1);
  c[ImGuiCol_TabActive] = ImVec4(1, 1, 1, 1);
  c[ImGuiCol_TabHovered] = ImVec4(0.80f, 0.86f, 0.93f, 1);
  c[ImGuiCol_TableHeaderBg] = ImVec4(0.90f, 0.91f, 0.92f, 1);
  c[ImGuiCol_TableRowBgAlt] = ImVec4(0.97f, 0.97f, 0.97f, 1);
  c[ImGuiCol_NavHighlight] = ImVec4(0.0f, 0.447f, 0.698f, 1.0f);
  c[ImGuiCol_Text] = ImVec4(0.08f, 0.08f, 0.08f, 1);
  c[ImGuiCol_TextDisabled] = ImVec4(0.42f, 0.42f, 0.42f, 1);
  style.ScaleAllSizes(scale);
  ImGui::GetStyle() = style;
}

}  // namespace exotune::ui
