// The device bar: which device, its state, faults and firmware, and the stop.
#include <imgui.h>

#include <cstdio>
#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

namespace {
std::uint32_t StateColor(DeviceState s) {
  switch (s) {
    case DeviceState::kDisconnected:
      return color::kGrey;
    case DeviceState::kIdle:
      return color::kBlue;
    case DeviceState::kAssisting:
      return color::kOk;
    case DeviceState::kFault:
    case DeviceState::kEstop:
      return color::kFault;
  }
  return color::kGrey;
}
}  // namespace

void DrawDeviceBar(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  (void)vs;
  const auto& d = m.device;
  const auto& r = detail::g_layout.device;
  if (detail::BeginPanel(kDeviceWindow, r, false)) {
    const float h = r.h - 2 * ImGui::GetStyle().WindowPadding.y;
    const float stop_w = 190.0f;
    ImGui::BeginGroup();
    // Line 1: device picker, state, fault.
    std::string current = "none";
    for (const auto& dev : d.discovered)
      if (dev.id == d.selected_id) current = dev.label;
    ImGui::AlignTextToFramePadding();
    ImGui::TextUnformatted("Device");
    ImGui::SameLine();
    if (BeginCombo("##device", current.c_str(), 210.0f)) {
      for (const auto& dev : d.discovered) {
        if (Selectable(dev.label.c_str(), dev.id == d.selected_id))
          out.Push(intent::SelectDevice{dev.id});
      }
      if (d.discovered.empty()) ImGui::TextDisabled("no device found on the network");
      EndCombo();
    }
    ImGui::SameLine();
    ImGui::PushFont(Font(FontRole::kBold));
    Badge(ToString(d.state), StateColor(d.state));
    ImGui::PopFont();
    ImGui::SameLine();
    if (d.fault != Fault::kNone) {
      char b[96];
      std::snprintf(b, sizeof b, "Fault %u: %.*s", static_cast<unsigned>(d.fault),
                    static_cast<int>(controller::ToString(d.fault).size()),
                    controller::ToString(d.fault).data());
      ImGui::AlignTextToFramePadding();
      ColoredText(color::kFault, b);
      ImGui::SameLine();
      if (Button(d.state == DeviceState::kEstop ? "Release stop" : "Clear fault"))
        out.Push(intent::ClearFault{});
    } else if (d.limit != Fault::kNone) {
      ImGui::AlignTextToFramePadding();
      ColoredText(color::kWarn, controller::ToString(d.limit));
    } else if (d.state != DeviceState::kDisconnected) {
      ImGui::AlignTextToFramePadding();
      ColoredText(color::kOk, "No faults");
    }
    // IMU calibration: standing still, assistance off.
    if (d.state != DeviceState::kDisconnected) {
      using C = DeviceView::Calibration;
      ImGui::SameLine(0, 14);
      ImGui::AlignTextToFramePadding();
      const char* what = d.calibration == C::kDone      ? "IMUs calibrated"
                         : d.calibration == C::kRunning ? "Calibrating: stand still..."
                         : d.calibration == C::kRefused ? "Calibration refused"
                                                        : "IMUs not calibrated";
      ColoredText(d.calibration == C::kDone      ? color::kOk
                  : d.calibration == C::kRefused ? color::kFault
                                                 : color::kWarn,
                  what);
      if (ImGui::IsItemHovered() && !d.calibration_text.empty())
        ImGui::SetTooltip("%s", d.calibration_text.c_str());
      ImGui::SameLine();
      const bool can = d.state == DeviceState::kIdle && d.calibration != C::kRunning;
      if (!can) ImGui::BeginDisabled();
      if (Button("Calibrate")) out.Push(intent::CalibrateImus{});
      if (!can) ImGui::EndDisabled();
    }
    // Line 2: firmware, loop, link, source.
    ImGui::AlignTextToFramePadding();
    ImGui::TextDisabled("Firmware");
    ImGui::SameLine();
    ImGui::TextUnformatted(d.firmware_profile.empty() ? "-" : d.firmware_profile.c_str());
    ImGui::SameLine(0, 14);
    ImGui::TextDisabled("Loop");
    ImGui::SameLine();
    ImGui::Text("%.0f Hz, %llu overruns", d.loop_hz, static_cast<unsigned long long>(d.overruns));
    if (d.status_age_s > 0.5) {
      ImGui::SameLine(0, 14);
      char b[64];
      std::snprintf(b, sizeof b, "no status for %.1f s", d.status_age_s);
      ColoredText(color::kFault, b);
    }
    if (!d.controlled_by.empty()) {
      ImGui::SameLine(0, 14);
      ColoredText(color::kWarn, "Another console has control (STOP only)");
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip(
            "%s last commanded the device and is still connected.\n"
            "The device refuses this console's commands except Stop and the e-stop\n"
            "until that console is closed or its link is lost.",
            d.controlled_by.c_str());
    }
    if (d.simulated) {
      ImGui::SameLine(0, 14);
      Badge(d.source_label.empty() ? "LOCAL SIMULATION" : d.source_label, color::kSimBadge);
      if (!d.sim_activities.empty()) {
        ImGui::SameLine();
        if (BeginCombo("##activity", d.sim_activity.c_str(), 150.0f)) {
          for (const auto& a : d.sim_activities)
            if (Selectable(a.c_str(), a == d.sim_activity)) out.Push(intent::SetSimActivity{a});
          EndCombo();
        }
        ImGui::SameLine();
        if (Button("Simulate fault")) out.Push(intent::InjectSimFault{});
      }
    }
    ImGui::EndGroup();
    // The stop: right-aligned, as tall as the bar, always drawn.
    ImGui::SameLine(r.w - stop_w - ImGui::GetStyle().WindowPadding.x);
    ImGui::PushFont(Font(FontRole::kLarge));
    if (ColorButton("STOP##estop", color::kStop, stop_w - 46.0f, h)) out.Push(intent::EStop{});
    ImGui::PopFont();
    ImGui::SameLine(0, 4);
    ImGui::BeginGroup();
    ImGui::TextDisabled("key");
    ImGui::PushFont(Font(FontRole::kBold));
    ImGui::TextUnformatted("Esc");
    ImGui::PopFont();
    ImGui::EndGroup();
  }
  ImGui::End();
}

}  // namespace exotune::ui
