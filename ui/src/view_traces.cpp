// Live traces: stacked time plots sharing one window (10-60 s), pause and scroll back,
// wheel to zoom, drag to pan (paused), heel strikes and parameter changes marked.
#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <exotune/controller/params.hpp>
#include <exotune/ui/plot.hpp>
#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

namespace {
constexpr double kDeg = controller::kRadToDeg;

void Interact(const PlotInteraction& it, const ConsoleModel& m, ViewState& vs) {
  if (it.wheel != 0.0f)
    vs.traces_window_s = std::clamp(vs.traces_window_s * (it.wheel > 0 ? 0.8 : 1.25), 10.0, 60.0);
  if (it.drag_dt_s != 0.0) {
    if (!vs.traces_paused) {
      vs.traces_paused = true;
      vs.traces_paused_at_s = m.now_s;
    }
    const double max_pan =
        std::max(0.0, vs.traces_paused_at_s - m.traces.oldest_time() - vs.traces_window_s);
    vs.traces_pan_s = std::clamp(vs.traces_pan_s - it.drag_dt_s, 0.0, max_pan);
  }
}
}  // namespace

void DrawTracesPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  (void)out;
  if (detail::BeginPanel(kTracesWindow, detail::g_layout.traces)) {
    // Toolbar.
    if (Button(vs.traces_paused ? "Resume  F9" : "Pause  F9", 96.0f)) {
      vs.traces_paused = !vs.traces_paused;
      vs.traces_paused_at_s = m.now_s;
      vs.traces_pan_s = 0.0;
    }
    ImGui::SameLine();
    ImGui::SetNextItemWidth(120.0f);
    SliderDouble("##window", &vs.traces_window_s, 10.0, 60.0, "window %.0f s");
    ImGui::SameLine();
    Checkbox("velocity", &vs.show_velocity);
    ImGui::SameLine();
    Checkbox("context", &vs.show_context);
    if (vs.traces_paused) {
      ImGui::SameLine();
      char b[48];
      std::snprintf(b, sizeof b, "PAUSED  %.0f s back",
                    vs.traces_pan_s + (m.now_s - vs.traces_paused_at_s));
      ColoredText(color::kWarn, b);
    }

    const double right = vs.traces_paused ? vs.traces_paused_at_s - vs.traces_pan_s : m.now_s;
    TimePlotSpec base;
    base.t1_s = right;
    base.t0_s = right - vs.traces_window_s;
    base.now_s = m.now_s;
    base.markers = &m.markers;
    base.heel_strikes = true;

    const TraceSeries angle[] = {{Channel::kHipLeft, kDeg, color::kLeft, "left", 1.0f},
                                 {Channel::kHipRight, kDeg, color::kRight, "right", 1.0f}};
    const TraceSeries vel[] = {{Channel::kVelLeft, kDeg, color::kLeft, "left", 1.0f},
                               {Channel::kVelRight, kDeg, color::kRight, "right", 1.0f}};
    const TraceSeries torque[] = {
        {Channel::kTauCmdLeft, 1.0, color::kLeft, "L cmd", 1.0f},
        {Channel::kTauCmdRight, 1.0, color::kRight, "R cmd", 1.0f},
        {Channel::kTauMeasLeft, 1.0, color::kLeftMeasured, "L meas", 1.0f},
        {Channel::kTauMeasRight, 1.0, color::kRightMeasured, "R meas", 1.0f}};
    const TraceSeries power[] = {{Channel::kPowLeft, 1.0, color::kLeft, "left", 1.0f},
                                 {Channel::kPowRight, 1.0, color::kRight, "right", 1.0f}};
    const TraceSeries context[] = {{Channel::kAlphaLeft, 1.0, color::kLeft, "\xCE\xB1 L", 1.0f},
                                   {Channel::kAlphaRight, 1.0, color::kRight, "\xCE\xB1 R", 1.0f},
                                   {Channel::kBeta, 1.0, color::kBluishGreen, "\xCE\xB2 STS", 1.0f},
                                   {Channel::kLoa, 1.0, color::kReddishPurple, "LoA", 2.0f}};

    const int plots = 3 + (vs.show_velocity ? 1 : 0) + (vs.show_context ? 1 : 0);
    const float avail = ImGui::GetContentRegionAvail().y;
    const float gap = ImGui::GetStyle().ItemSpacing.y;
    const float h = (avail - gap * static_cast<float>(plots - 1)) / static_cast<float>(plots);
    const float w = ImGui::GetContentRegionAvail().x;
    int drawn = 0;
    auto plot = [&](const char* id, const char* title, std::span<const TraceSeries> s, double lo,
                    double hi, bool fixed) {
      TimePlotSpec spec = base;
      spec.id = id;
      spec.title = title;
      spec.y_min = lo;
      spec.y_max = hi;
      spec.auto_y = !fixed;
      spec.show_time_labels = ++drawn == plots;
      Interact(TimePlot(m.traces, spec, s, ImVec2(w, h)), m, vs);
    };
    plot("##angle", "Hip angle [deg]", angle, -20, 40, false);
    if (vs.show_velocity) plot("##vel", "Hip velocity [deg/s]", vel, -100, 100, false);
    plot("##torque", "Exo torque [N·m]", torque, -5, 5, false);
    plot("##power", "Exo power [W]", power, -10, 10, false);
    if (vs.show_context) plot("##context", "Context [0-1]", context, 0, 1, true);
  }
  ImGui::End();
}

}  // namespace exotune::ui
