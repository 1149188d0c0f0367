// The assistance panel: level of assistance (current and target, large), peak torques
// per side, start/stop, a rate-limited target and the auto-ramp to a torque target.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

void DrawAssistancePanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  const auto& a = m.assistance;
  if (detail::BeginPanel(kAssistanceWindow, detail::g_layout.assistance)) {
    const bool faulted =
        m.device.state == DeviceState::kFault || m.device.state == DeviceState::kEstop;
    const bool connected = m.device.state != DeviceState::kDisconnected;
    if (!vs.loa_target_touched) vs.loa_target_edit = a.loa_target;
    char b[64];

    // Current level, large; target beside it.
    ImGui::TextDisabled("Level of assistance");
    ImGui::PushFont(Font(FontRole::kLarge));
    std::snprintf(b, sizeof b, "%.0f %%", a.loa * 100.0);
    ColoredText(a.running ? color::kOk : color::kGrey, b);
    ImGui::PopFont();
    ImGui::SameLine(0, 12);
    ImGui::BeginGroup();
    ImGui::TextDisabled("target");
    ImGui::PushFont(Font(FontRole::kBold));
    ImGui::Text("%.0f %%", a.loa_target * 100.0);
    ImGui::PopFont();
    ImGui::EndGroup();
    ImGui::SameLine(0, 14);
    ImGui::BeginGroup();
    ImGui::TextDisabled("ramp");
    ImGui::Text("%.1f %%/s", std::min(a.rate_per_s, a.rate_max_per_s) * 100.0);
    ImGui::EndGroup();
    // Bar: filled to the current level, a tick at the target.
    {
      const ImVec2 p = ImGui::GetCursorScreenPos();
      const float w = ImGui::GetContentRegionAvail().x, h = 8.0f;
      ImDrawList* dl = ImGui::GetWindowDrawList();
      dl->AddRectFilled(p, ImVec2(p.x + w, p.y + h), color::Rgb(0xDDDDDD), 2.0f);
      dl->AddRectFilled(p,
                        ImVec2(p.x + w * static_cast<float>(std::clamp(a.loa, 0.0, 1.0)), p.y + h),
                        a.running ? color::kOk : color::kGrey, 2.0f);
      const float tx = p.x + w * static_cast<float>(std::clamp(a.loa_target, 0.0, 1.0));
      dl->AddLine(ImVec2(tx, p.y - 3), ImVec2(tx, p.y + h + 3), color::kBlack, 2.0f);
      ImGui::Dummy(ImVec2(w, h + 2));
    }

    // Peak extension torque per side over the last strides.
    ImGui::TextDisabled("Peak extension torque, last %d strides",
                        static_cast<int>(m.strides.keep()));
    for (int s = 0; s < 2; ++s) {
      const auto& st = m.strides.side(s);
      if (s == 1) ImGui::SameLine(0, 16);
      ImGui::BeginGroup();
      ImGui::PushFont(Font(FontRole::kBold));
      ColoredText(s == 0 ? color::kLeft : color::kRight, s == 0 ? "Left" : "Right");
      ImGui::PopFont();
      ImGui::PushFont(Font(FontRole::kLarge));
      if (st.strides > 0)
        std::snprintf(b, sizeof b, "%.1f", st.peak_extension_Nm);
      else
        std::snprintf(b, sizeof b, "--");
      ColoredText(s == 0 ? color::kLeft : color::kRight, b);
      ImGui::PopFont();
      ImGui::EndGroup();
    }
    ImGui::SameLine(0, 10);
    ImGui::BeginGroup();
    ImGui::TextUnformatted("N·m");
    ImGui::TextDisabled("limit %.0f", m.params.applied[ParamId::kOutTorqueLimit]);
    ImGui::EndGroup();

    // Start / stop.
    ImGui::Spacing();
    const float half = (ImGui::GetContentRegionAvail().x - ImGui::GetStyle().ItemSpacing.x) * 0.5f;
    if (ColorButton("Start assistance  F5", color::kOk, half, 28.0f,
                    connected && !faulted && !a.running))
      out.Push(intent::StartAssistance{});
    ImGui::SameLine();
    if (ColorButton("Stop assistance  F6", color::kBlue, half, 28.0f, a.running))
      out.Push(intent::StopAssistance{});

    // Target and ramp rate.
    const float label_w = 58.0f;
    const float entry_w = 58.0f;
    ImGui::AlignTextToFramePadding();
    ImGui::TextUnformatted("Target");
    ImGui::SameLine(label_w);
    double pct = vs.loa_target_edit * 100.0;
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - entry_w - 6);
    if (SliderDouble("##loa_target", &pct, 0.0, 100.0, "%.0f %%")) {
      vs.loa_target_edit = pct / 100.0;
      vs.loa_target_touched = true;
    }
    const bool slider_released = ImGui::IsItemDeactivatedAfterEdit();
    ImGui::SameLine(0, 6);
    double entry = vs.loa_target_edit * 100.0;
    const bool entry_done = InputDouble("##loa_target_entry", &entry, "%.0f", entry_w);
    if (entry_done) {
      vs.loa_target_edit = std::clamp(entry, 0.0, 100.0) / 100.0;
    }
    if (slider_released || entry_done) {
      out.Push(intent::SetLoaTarget{vs.loa_target_edit, vs.ramp_rate_edit});
      vs.loa_target_touched = false;
    }
    ImGui::AlignTextToFramePadding();
    ImGui::TextUnformatted("Ramp");
    ImGui::SameLine(label_w);
    double rate_pct = vs.ramp_rate_edit * 100.0;
    ImGui::SetNextItemWidth(ImGui::GetContentRegionAvail().x - entry_w - 6);
    if (SliderDouble("##ramp_rate", &rate_pct, 0.1, a.rate_max_per_s * 100.0, "%.1f %%/s"))
      vs.ramp_rate_edit = rate_pct / 100.0;
    if (ImGui::IsItemDeactivatedAfterEdit())
      out.Push(intent::SetLoaTarget{a.loa_target, vs.ramp_rate_edit});
    ImGui::SameLine(0, 6);
    ImGui::TextDisabled("max %.0f", a.rate_max_per_s * 100.0);

    // Auto-ramp to a peak extension torque.
    ImGui::Separator();
    ImGui::AlignTextToFramePadding();
    ImGui::TextUnformatted("Auto-ramp to");
    ImGui::SameLine();
    InputDouble("N·m##auto_target", &vs.auto_target_Nm, "%.1f", 52.0f);
    vs.auto_target_Nm = std::clamp(vs.auto_target_Nm, 1.0, 25.0);
    ImGui::SameLine();
    if (a.auto_ramp == AssistanceView::AutoRamp::kOff) {
      if (ColorButton("Auto-ramp", color::kBlue, ImGui::GetContentRegionAvail().x, 0,
                      connected && !faulted))
        out.Push(intent::StartAutoRamp{vs.auto_target_Nm, vs.ramp_rate_edit});
    } else {
      if (Button("Cancel##autoramp", ImGui::GetContentRegionAvail().x))
        out.Push(intent::CancelAutoRamp{});
    }
    if (!a.auto_status.empty()) {
      ImGui::PushTextWrapPos(0.0f);
      ColoredText(a.auto_ramp == AssistanceView::AutoRamp::kHolding ? color::kOk : color::kBlack,
                  a.auto_status);
      ImGui::PopTextWrapPos();
    } else {
      ImGui::TextDisabled("Raises the target until the peak extension torque");
      ImGui::TextDisabled("of either side reaches the goal, then holds.");
    }
  }
  ImGui::End();
}

}  // namespace exotune::ui
