// The session log: every change, apply, fault and note, newest at the bottom.
#include <imgui.h>

#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

void DrawLogPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  if (detail::BeginPanel(kLogWindow, detail::g_layout.log)) {
    const float row = ImGui::GetFrameHeightWithSpacing();
    ImGui::BeginChild("##logrows", ImVec2(0, -row), true);
    for (const auto& e : m.log) {
      ImGui::TextDisabled("%s", detail::Clock(e.t_s).c_str());
      ImGui::SameLine(52);
      std::uint32_t c = color::kBlack;
      if (e.level == LogEntry::Level::kChange) c = color::kBlue;
      if (e.level == LogEntry::Level::kWarning) c = color::kWarn;
      if (e.level == LogEntry::Level::kFault) c = color::kFault;
      ImGui::PushTextWrapPos(0.0f);
      ColoredText(c, e.text);
      ImGui::PopTextWrapPos();
    }
    if (vs.log_follow) ImGui::SetScrollHereY(1.0f);
    ImGui::EndChild();
    const float add_w = 46.0f;
    const bool done = InputText("##sessionnote", vs.session_note.data(), vs.session_note.size(),
                                ImGui::GetContentRegionAvail().x - add_w - 4,
                                ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine(0, 4);
    if ((Button("Note", add_w) || done) && vs.session_note[0] != 0) {
      out.Push(intent::AddNote{vs.session_note.data()});
      vs.session_note[0] = 0;
    }
  }
  ImGui::End();
}

}  // namespace exotune::ui
