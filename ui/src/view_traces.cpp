// Live traces: stacked time plots sharing one window (10-60 s), pause and scroll back,
// wheel to zoom, drag to pan (paused), heel strikes and parameter changes marked.
#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exotune/controller/params.hpp>
#include <exotune/ui/plot.hpp>
#include <exotune/ui/views.hpp>
#include <string>
#include <vector>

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

// One stacked plot: what DrawTracesPanel draws and TracePlots reports.
struct PlotDef {
  const char* id;
  std::string title;
  std::vector<TraceSeries> series;
  double lo, hi;
  bool fixed;
};

// The visible window's right edge (device time).
double WindowRight(const ConsoleModel& m, const ViewState& vs) {
  return vs.traces_paused ? vs.traces_paused_at_s - vs.traces_pan_s : m.now_s;
}

std::vector<PlotDef> BuildPlots(const ConsoleModel& m, const ViewState& vs) {
  std::vector<PlotDef> p;
  p.push_back({"##angle",
               "Hip angle [deg]",
               {{Channel::kHipLeft, kDeg, color::kLeft, "left", 1.0f},
                {Channel::kHipRight, kDeg, color::kRight, "right", 1.0f}},
               -20,
               40,
               false});
  if (vs.show_velocity)
    p.push_back({"##vel",
                 "Hip velocity [deg/s]",
                 {{Channel::kVelLeft, kDeg, color::kLeft, "left", 1.0f},
                  {Channel::kVelRight, kDeg, color::kRight, "right", 1.0f}},
                 -100,
                 100,
                 false});
  p.push_back({"##torque",
               "Exo torque [N·m]",
               {{Channel::kTauCmdLeft, 1.0, color::kLeft, "L cmd", 1.0f},
                {Channel::kTauCmdRight, 1.0, color::kRight, "R cmd", 1.0f},
                {Channel::kTauMeasLeft, 1.0, color::kLeftMeasured, "L meas", 1.0f},
                {Channel::kTauMeasRight, 1.0, color::kRightMeasured, "R meas", 1.0f}},
               -5,
               5,
               false});
  // Issue 4: the in-silico energetics, live. Only the simulator knows the participant's
  // moment, so this is labelled simulated and never drawn for hardware: the power plot's
  // title adds the change of biological positive work (W+) over the window in view, and
  // a plot of the moments follows (one legend entry each: the panel is narrow).
  std::string power_title = "Exo power [W]";
  if (m.device.sim_truth) {
    const double right = WindowRight(m, vs);
    const double r =
        ComputeSimPositiveWork(m.traces, right - vs.traces_window_s, right).reduction();
    if (std::isfinite(r)) {
      char t[64];
      std::snprintf(t, sizeof t, ", simulated bio W+ %+.0f %%", -100.0 * r);
      power_title += t;
    }
  }
  p.push_back({"##power",
               power_title,
               {{Channel::kPowLeft, 1.0, color::kLeft, "left", 1.0f},
                {Channel::kPowRight, 1.0, color::kRight, "right", 1.0f}},
               -10,
               10,
               false});
  if (m.device.sim_truth)
    p.push_back({"##simmoment",
                 "Simulated hip moment [N·m]",
                 {{Channel::kNormLeft, 1.0, color::kLeftMeasured, "norm", 1.0f},
                  {Channel::kNormRight, 1.0, color::kRightMeasured, "", 1.0f},
                  {Channel::kBioLeft, 1.0, color::kLeft, "bio=norm\u2212exo", 1.5f},
                  {Channel::kBioRight, 1.0, color::kRight, "", 1.5f}},
                 -20,
                 20,
                 false});
  if (vs.show_context)
    p.push_back({"##context",
                 "Context [0-1]",
                 {{Channel::kAlphaLeft, 1.0, color::kLeft, "\xCE\xB1 L", 1.0f},
                  {Channel::kAlphaRight, 1.0, color::kRight, "\xCE\xB1 R", 1.0f},
                  {Channel::kBeta, 1.0, color::kBluishGreen, "\xCE\xB2 STS", 1.0f},
                  {Channel::kLoa, 1.0, color::kReddishPurple, "LoA", 2.0f}},
                 0,
                 1,
                 true});
  return p;
}
}  // namespace

std::vector<TracePlotInfo> TracePlots(const ConsoleModel& m, const ViewState& vs) {
  std::vector<TracePlotInfo> v;
  for (const PlotDef& d : BuildPlots(m, vs)) {
    TracePlotInfo i{d.id, d.title, {}};
    for (const TraceSeries& s : d.series) i.labels.emplace_back(s.label);
    v.push_back(std::move(i));
  }
  return v;
}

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

    const double right = WindowRight(m, vs);
    TimePlotSpec base;
    base.t1_s = right;
    base.t0_s = right - vs.traces_window_s;
    base.now_s = m.now_s;
    base.markers = &m.markers;
    base.heel_strikes = true;

    const std::vector<PlotDef> defs = BuildPlots(m, vs);
    const int plots = static_cast<int>(defs.size());
    const float avail = ImGui::GetContentRegionAvail().y;
    const float gap = ImGui::GetStyle().ItemSpacing.y;
    const float h = (avail - gap * static_cast<float>(plots - 1)) / static_cast<float>(plots);
    const float w = ImGui::GetContentRegionAvail().x;
    int drawn = 0;
    for (const PlotDef& d : defs) {
      TimePlotSpec spec = base;
      spec.id = d.id;
      spec.title = d.title.c_str();
      spec.y_min = d.lo;
      spec.y_max = d.hi;
      spec.auto_y = !d.fixed;
      spec.show_time_labels = ++drawn == plots;
      Interact(TimePlot(m.traces, spec, d.series, ImVec2(w, h)), m, vs);
    }
  }
  ImGui::End();
}

}  // namespace exotune::ui
