// Thin wrappers over ImGui widgets that record themselves for scripts
// (automation.hpp), plus the few composite widgets the panels share.
#pragma once

#include <cstdint>
#include <string_view>

struct ImVec2;

namespace exotune::ui {

bool Button(const char* label, float width = 0.0f, float height = 0.0f);
// A filled button in a strong colour (the stop, apply); disabled draws greyed out.
bool ColorButton(const char* label, std::uint32_t color, float width, float height,
                 bool enabled = true);
bool Checkbox(const char* label, bool* v);
bool SliderDouble(const char* label, double* v, double min, double max, const char* format,
                  int extra_flags = 0);
// A text field; returns true when the user finished editing (Enter or focus left)
// after changing it.
bool InputText(const char* label, char* buf, std::size_t size, float width, int flags = 0);
bool InputDouble(const char* label, double* v, const char* format, float width);
bool Selectable(const char* label, bool selected);
bool BeginCombo(const char* label, const char* preview, float width);
void EndCombo();
bool TabItem(const char* label);  // BeginTabItem + record; call ImGui::EndTabItem if true

// A (?) that shows `text` in a tooltip when hovered (imgui_demo.cpp's HelpMarker).
void HelpMarker(std::string_view text);
// A rounded label with a coloured background: device state, "LOCAL SIMULATION".
void Badge(std::string_view text, std::uint32_t bg, std::uint32_t fg = 0xFFFFFFFF);
// Text in a colour.
void ColoredText(std::uint32_t color, std::string_view text);
// A small coloured swatch (legends).
void Swatch(std::uint32_t color, float w = 14.0f, float h = 3.0f);

}  // namespace exotune::ui
