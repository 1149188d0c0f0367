// The participant panel: who, the session, and the profile versions (revert in one click).
#include <imgui.h>

#include <cstdio>
#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

void DrawParticipantPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  const auto& p = m.participant;
  if (detail::BeginPanel(kParticipantWindow, detail::g_layout.participant)) {
    const ParticipantInfo* active =
        p.active >= 0 && p.active < static_cast<int>(p.participants.size())
            ? &p.participants[static_cast<std::size_t>(p.active)]
            : nullptr;
    ImGui::AlignTextToFramePadding();
    ImGui::TextUnformatted("Code");
    ImGui::SameLine();
    if (BeginCombo("##participant", active ? active->code.c_str() : "choose...", 96.0f)) {
      for (const auto& q : p.participants)
        if (Selectable(q.code.c_str(), active && q.code == active->code))
          out.Push(intent::SelectParticipant{q.code});
      if (p.participants.empty()) ImGui::TextDisabled("none yet");
      EndCombo();
    }
    if (active) {
      ImGui::SameLine();
      ImGui::Text("%.1f kg  %.2f m", active->body_mass_kg, active->height_m);
    }
    // New participant, one line.
    InputText("##newcode", vs.new_code.data(), vs.new_code.size(), 62.0f);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("De-identified code of a new participant");
    ImGui::SameLine(0, 3);
    InputDouble("kg##newmass", &vs.new_mass_kg, "%.1f", 46.0f);
    ImGui::SameLine(0, 3);
    InputDouble("m##newheight", &vs.new_height_m, "%.2f", 40.0f);
    ImGui::SameLine(0, 3);
    const bool can_create = vs.new_code[0] != 0 && vs.new_mass_kg > 20 && vs.new_mass_kg < 250 &&
                            vs.new_height_m > 0.5 && vs.new_height_m < 2.5;
    if (!can_create) ImGui::BeginDisabled();
    if (Button("Create")) {
      out.Push(intent::CreateParticipant{vs.new_code.data(), vs.new_mass_kg, vs.new_height_m});
      vs.new_code[0] = 0;
    }
    if (!can_create) ImGui::EndDisabled();

    // Session.
    if (p.session_active) {
      ColoredText(color::kOk, "Session recording");
      ImGui::SameLine();
      ImGui::Text("%s", detail::Clock(m.now_s - p.session_start_s).c_str());
      ImGui::SameLine();
      if (Button("End session")) out.Push(intent::EndSession{});
    } else {
      if (!active) ImGui::BeginDisabled();
      if (Button("Start session")) out.Push(intent::StartSession{});
      if (!active) ImGui::EndDisabled();
      ImGui::SameLine();
      ImGui::TextDisabled(active ? "not recording" : "choose a participant first");
    }
    if (!p.store_error.empty()) {
      // Wrapped: the reason is the point ("not a database", "disk full", the file).
      ImGui::PushTextWrapPos(0.0f);
      ColoredText(color::kFault, p.store_error);
      ImGui::PopTextWrapPos();
    } else if (!p.store_label.empty()) {
      ImGui::PushTextWrapPos(0.0f);
      ImGui::TextDisabled("Records: %s", p.store_label.c_str());
      ImGui::PopTextWrapPos();
    }

    // Profile versions, newest first.
    ImGui::Separator();
    ImGui::PushFont(Font(FontRole::kBold));
    ImGui::TextUnformatted("Profile versions");
    ImGui::PopFont();
    ImGui::BeginChild("##versions", ImVec2(0, 0), false);
    if (p.versions.empty()) ImGui::TextDisabled("none yet: the device runs its defaults");
    for (auto it = p.versions.rbegin(); it != p.versions.rend(); ++it) {
      const bool running = it->version == m.params.applied_version;
      ImGui::PushID(it->version);
      ImGui::AlignTextToFramePadding();
      if (running) {
        ImGui::PushFont(Font(FontRole::kBold));
        ImGui::Text("v%d", it->version);
        ImGui::PopFont();
      } else {
        ImGui::Text("v%d", it->version);
      }
      ImGui::SameLine(34);
      ImGui::TextDisabled("%s", detail::Clock(it->t_s).c_str());
      ImGui::SameLine(80);
      const std::string note = it->note.empty() ? "(no note)" : it->note;
      const float avail = ImGui::GetContentRegionAvail().x - 66.0f;
      ImGui::PushClipRect(
          ImGui::GetCursorScreenPos(),
          ImVec2(ImGui::GetCursorScreenPos().x + avail, ImGui::GetCursorScreenPos().y + 40), true);
      ImGui::TextUnformatted(note.c_str());
      ImGui::PopClipRect();
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", note.c_str());
      ImGui::SameLine(ImGui::GetWindowContentRegionMax().x - 62.0f);
      if (running) {
        ColoredText(color::kOk, "running");
      } else {
        char label[32];
        std::snprintf(label, sizeof label, "Revert##v%d", it->version);
        if (Button(label, 60.0f)) out.Push(intent::RevertToVersion{it->version});
      }
      ImGui::PopID();
    }
    ImGui::EndChild();
  }
  ImGui::End();
}

}  // namespace exotune::ui
