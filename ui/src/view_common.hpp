// Shared by the view files only (not installed).
#pragma once

#include <imgui.h>

#include <exotune/ui/theme.hpp>
#include <exotune/ui/widgets.hpp>
#include <string>

namespace exotune::ui::detail {

struct Rect {
  float x = 0, y = 0, w = 0, h = 0;
};
// Where each panel goes for a display size (DrawConsole's fixed layout).
struct Layout {
  Rect device, participant, assistance, log, traces, stride, parameters, preview;
};
Layout ComputeLayout(float w, float h, float scale);
extern Layout g_layout;  // the layout of the current frame (set by DrawConsole)

// Begin a fixed panel at r (always call ImGui::End after, as with ImGui::Begin).
bool BeginPanel(const char* title, const Rect& r, bool title_bar = true);
// mm:ss
std::string Clock(double t_s);

inline ImVec4 Col(std::uint32_t c) { return ImGui::ColorConvertU32ToFloat4(c); }

}  // namespace exotune::ui::detail
