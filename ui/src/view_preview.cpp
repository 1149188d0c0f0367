// The preview: the law in silico over the normative activities, draft against applied,
// with the cosine similarity (SIM) of each to the biological curves (the paper's Table I).
#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <exotune/ui/plot.hpp>
#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

void DrawPreviewPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  (void)out;
  const auto& p = m.preview;
  if (detail::BeginPanel(kPreviewWindow, detail::g_layout.preview)) {
    if (p.activities.empty()) {
      ImGui::TextDisabled("%s", p.note.empty() ? "No normative data loaded." : p.note.c_str());
      ImGui::End();
      return;
    }
    vs.preview_activity =
        std::clamp(vs.preview_activity, 0, static_cast<int>(p.activities.size()) - 1);
    const auto& act = p.activities[static_cast<std::size_t>(vs.preview_activity)];
    const float table_w = 212.0f;
    const ImVec2 avail = ImGui::GetContentRegionAvail();

    // SIM table: one row per activity; a row picks the curves shown.
    ImGui::BeginChild("##simtable", ImVec2(table_w, avail.y), false);
    ImGui::TextDisabled("Power SIM vs biology");
    if (ImGui::BeginTable("##sim", 3, ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingFixedFit)) {
      ImGui::TableSetupColumn("Activity", ImGuiTableColumnFlags_WidthStretch);
      ImGui::TableSetupColumn("device", ImGuiTableColumnFlags_WidthFixed, 44.0f);
      ImGui::TableSetupColumn("draft", ImGuiTableColumnFlags_WidthFixed, 38.0f);
      ImGui::TableHeadersRow();
      for (std::size_t i = 0; i < p.activities.size(); ++i) {
        const auto& a = p.activities[i];
        ImGui::TableNextRow();
        ImGui::TableSetColumnIndex(0);
        char label[96];
        std::snprintf(label, sizeof label, "%s##act%zu", a.label.c_str(), i);
        if (Selectable(label, static_cast<int>(i) == vs.preview_activity))
          vs.preview_activity = static_cast<int>(i);
        ImGui::TableSetColumnIndex(1);
        ImGui::Text("%.2f", a.sim_power_applied);
        ImGui::TableSetColumnIndex(2);
        if (p.draft_differs) {
          const double d = a.sim_power_draft - a.sim_power_applied;
          const std::uint32_t c = d > 0.005    ? color::kOk
                                  : d < -0.005 ? color::kFault
                                               : color::kBlack;
          char b[16];
          std::snprintf(b, sizeof b, "%.2f", a.sim_power_draft);
          ColoredText(c, b);
        } else {
          ImGui::TextDisabled("-");
        }
      }
      ImGui::EndTable();
    }
    // One legend for both plots (they are too narrow for one each).
    auto legend = [](std::uint32_t c, const char* text, bool dashed) {
      const ImVec2 q = ImGui::GetCursorScreenPos();
      const float y = q.y + ImGui::GetTextLineHeight() * 0.5f;
      ImDrawList* dl = ImGui::GetWindowDrawList();
      if (dashed) {
        dl->AddLine(ImVec2(q.x, y), ImVec2(q.x + 7, y), c, 2.5f);
        dl->AddLine(ImVec2(q.x + 11, y), ImVec2(q.x + 18, y), c, 2.5f);
      } else {
        dl->AddLine(ImVec2(q.x, y), ImVec2(q.x + 18, y), c, 2.5f);
      }
      ImGui::Dummy(ImVec2(20, ImGui::GetTextLineHeight()));
      ImGui::SameLine(0, 2);
      ImGui::TextUnformatted(text);
    };
    legend(color::kBio, "biology", false);
    ImGui::SameLine(0, 8);
    legend(color::kApplied, "device", false);
    ImGui::SameLine(0, 8);
    legend(color::kDraft, "draft", true);
    ImGui::TextDisabled("Left hip, %.0f kg, LoA %.0f %%", p.body_mass_kg, p.loa * 100.0);
    if (p.draft_differs) {
      ImGui::TextDisabled("Peak ext. %.1f \xE2\x86\x92 %.1f N·m", act.peak_ext_applied_Nm,
                          act.peak_ext_draft_Nm);
    }
    if (!p.note.empty()) ImGui::TextDisabled("%s", p.note.c_str());
    ImGui::EndChild();

    // Curves of the chosen activity: torque and power per kg over the cycle.
    ImGui::SameLine();
    ImGui::BeginGroup();
    const float w = ImGui::GetContentRegionAvail().x;
    const float h = (avail.y - ImGui::GetStyle().ItemSpacing.y) * 0.5f;
    const int n = static_cast<int>(act.phase.size());
    const bool dd = p.draft_differs;
    CurveSeries torque[3] = {
        {act.phase.data(), act.bio_torque.data(), nullptr, n, color::kBio, "biology", 2.0f, false},
        {act.phase.data(), act.exo_torque_applied.data(), nullptr, n, color::kApplied, "device",
         2.0f, false},
        {act.phase.data(), act.exo_torque_draft.data(), nullptr, dd ? n : 0, color::kDraft, "draft",
         2.0f, true}};
    CurvePlotSpec ts;
    ts.id = "##prev_torque";
    ts.title = "Torque [N·m/kg]";
    ts.y_min = -0.5;
    ts.y_max = 0.5;
    ts.x_label = "%";
    ts.legend = false;
    CurvePlot(ts, std::span<const CurveSeries>(torque, dd ? 3 : 2), ImVec2(w, h));
    CurveSeries power[3] = {
        {act.phase.data(), act.bio_power.data(), nullptr, n, color::kBio, "biology", 2.0f, false},
        {act.phase.data(), act.exo_power_applied.data(), nullptr, n, color::kApplied, "device",
         2.0f, false},
        {act.phase.data(), act.exo_power_draft.data(), nullptr, dd ? n : 0, color::kDraft, "draft",
         2.0f, true}};
    CurvePlotSpec ps = ts;
    ps.id = "##prev_power";
    ps.title = "Power [W/kg]";
    ps.legend = false;
    CurvePlot(ps, std::span<const CurveSeries>(power, dd ? 3 : 2), ImVec2(w, h));
    ImGui::EndGroup();
  }
  ImGui::End();
}

}  // namespace exotune::ui
