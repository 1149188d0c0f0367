#include <imgui.h>
#include <imgui_internal.h>

#include <exotune/ui/automation.hpp>
#include <exotune/ui/widgets.hpp>
#include <string>

namespace exotune::ui {
namespace {
void Track(const char* label) {
  if (WidgetRegistry* r = GetWidgetRegistry()) r->Record(label);
}
}  // namespace

bool Button(const char* label, float width, float height) {
  const bool pressed = ImGui::Button(label, ImVec2(width, height));
  Track(label);
  return pressed;
}

bool ColorButton(const char* label, std::uint32_t color, float width, float height, bool enabled) {
  const ImVec4 c = ImGui::ColorConvertU32ToFloat4(color);
  const ImVec4 hover(c.x * 0.85f, c.y * 0.85f, c.z * 0.85f, 1.0f);
  const ImVec4 active(c.x * 0.7f, c.y * 0.7f, c.z * 0.7f, 1.0f);
  if (!enabled) ImGui::BeginDisabled();
  ImGui::PushStyleColor(ImGuiCol_Button, c);
  ImGui::PushStyleColor(ImGuiCol_ButtonHovered, hover);
  ImGui::PushStyleColor(ImGuiCol_ButtonActive, active);
  ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 1, 1, 1));
  const bool pressed = ImGui::Button(label, ImVec2(width, height));
  Track(label);
  ImGui::PopStyleColor(4);
  if (!enabled) ImGui::EndDisabled();
  return pressed && enabled;
}

bool Checkbox(const char* label, bool* v) {
  const bool changed = ImGui::Checkbox(label, v);
  Track(label);
  return changed;
}

bool SliderDouble(const char* label, double* v, double min, double max, const char* format,
                  int extra_flags) {
  const bool changed = ImGui::SliderScalar(label, ImGuiDataType_Double, v, &min, &max, format,
                                           ImGuiSliderFlags_AlwaysClamp | extra_flags);
  Track(label);
  return changed;
}

bool InputText(const char* label, char* buf, std::size_t size, float width, int flags) {
  if (width > 0) ImGui::SetNextItemWidth(width);
  ImGui::InputText(label, buf, size, flags);
  Track(label);
  return ImGui::IsItemDeactivatedAfterEdit();
}

bool InputDouble(const char* label, double* v, const char* format, float width) {
  if (width > 0) ImGui::SetNextItemWidth(width);
  ImGui::InputDouble(label, v, 0.0, 0.0, format, ImGuiInputTextFlags_AutoSelectAll);
  Track(label);
  return ImGui::IsItemDeactivatedAfterEdit();
}

bool Selectable(const char* label, bool selected) {
  const bool pressed = ImGui::Selectable(label, selected);
  Track(label);
  return pressed;
}

bool BeginCombo(const char* label, const char* preview, float width) {
  if (width > 0) ImGui::SetNextItemWidth(width);
  const bool open = ImGui::BeginCombo(label, preview);
  Track(label);
  return open;
}
void EndCombo() { ImGui::EndCombo(); }

bool TabItem(const char* label) {
  const bool open = ImGui::BeginTabItem(label);
  Track(label);
  return open;
}

void HelpMarker(std::string_view text) {
  ImGui::TextDisabled("(?)");
  if (ImGui::IsItemHovered()) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 28.0f);
    ImGui::TextUnformatted(text.data(), text.data() + text.size());
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

void Badge(std::string_view text, std::uint32_t bg, std::uint32_t fg) {
  const ImVec2 pad(6.0f, 2.0f);
  const ImVec2 ts = ImGui::CalcTextSize(text.data(), text.data() + text.size());
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const ImVec2 size(ts.x + 2 * pad.x, ts.y + 2 * pad.y);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(p, ImVec2(p.x + size.x, p.y + size.y), bg, 3.0f);
  dl->AddText(ImVec2(p.x + pad.x, p.y + pad.y), fg, text.data(), text.data() + text.size());
  ImGui::Dummy(size);
}

void ColoredText(std::uint32_t color, std::string_view text) {
  ImGui::PushStyleColor(ImGuiCol_Text, color);
  ImGui::TextUnformatted(text.data(), text.data() + text.size());
  ImGui::PopStyleColor();
}

void Swatch(std::uint32_t color, float w, float h) {
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const float line_h = ImGui::GetTextLineHeight();
  const float y = p.y + line_h * 0.5f - h * 0.5f;
  ImGui::GetWindowDrawList()->AddRectFilled(ImVec2(p.x, y), ImVec2(p.x + w, y + h), color);
  ImGui::Dummy(ImVec2(w, line_h));
}

}  // namespace exotune::ui
