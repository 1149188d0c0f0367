// The session log: every change, apply, fault and note, newest at the bottom.
#include <imgui.h>

#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

void DrawLogPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  if (detail::BeginPanel(kLogWindow, detail::g_layout.log)) {
    const float row = ImGui::GetFrameHeightWithSpacing();
    // Which log: this session's, live, or a past one of the participant (review).
    const auto& rv = m.review;
    std::string current = "Live session log";
    for (const auto& s : rv.sessions)
      if (s.id == rv.selected) current = s.label;
    if (BeginCombo("##review", current.c_str(), ImGui::GetContentRegionAvail().x - 60.0f)) {
      if (Selectable("Live session log", rv.selected == 0)) out.Push(intent::ReviewSession{0});
      for (const auto& s : rv.sessions)
        if (Selectable(s.label.c_str(), s.id == rv.selected)) out.Push(intent::ReviewSession{s.id});
      if (rv.sessions.empty()) ImGui::TextDisabled("no past sessions of this participant");
      EndCombo();
    }
    ImGui::SameLine(0, 4);
    if (Button("Export", ImGui::GetContentRegionAvail().x))
      out.Push(intent::ExportSession{rv.selected});
    const bool review = rv.selected != 0;
    ImGui::BeginChild("##logrows", ImVec2(0, review ? 0 : -row), true);
    for (const auto& e : review ? rv.events : m.log) {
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
    if (vs.log_follow && !review) ImGui::SetScrollHereY(1.0f);
    ImGui::EndChild();
    if (review) {
      ImGui::End();
      return;
    }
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
