// The stride view: exo torque and power per side over the gait cycle, mean ±1 SD of the
// last strides (heel strike to heel strike), as in the paper's figures.
#include <imgui.h>

#include <array>
#include <cstdio>
#include <exotune/ui/plot.hpp>
#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

void DrawStridePanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  (void)vs;
  (void)out;
  if (detail::BeginPanel(kStrideWindow, detail::g_layout.stride)) {
    const auto& L = m.strides.side(0);
    const auto& R = m.strides.side(1);
    if (L.strides + R.strides == 0) {
      ImGui::TextDisabled("Waiting for strides: walk a few steps (heel strike to heel strike).");
    } else {
      ImGui::Text("Mean \xC2\xB1 1 SD of the last strides:");
      ImGui::SameLine();
      char b[80];
      std::snprintf(b, sizeof b, "left %d (%.2f s)", L.strides, L.stride_time_s);
      ColoredText(color::kLeft, b);
      ImGui::SameLine();
      std::snprintf(b, sizeof b, "right %d (%.2f s)", R.strides, R.stride_time_s);
      ColoredText(color::kRight, b);
    }
    static const std::array<float, StrideStats::kBins> phase = [] {
      std::array<float, StrideStats::kBins> p{};
      for (int i = 0; i < StrideStats::kBins; ++i)
        p[static_cast<std::size_t>(i)] = static_cast<float>(i) / (StrideStats::kBins - 1);
      return p;
    }();
    const int nl = L.strides > 0 ? StrideStats::kBins : 0;
    const int nr = R.strides > 0 ? StrideStats::kBins : 0;
    const ImVec2 avail = ImGui::GetContentRegionAvail();
    const float w = (avail.x - ImGui::GetStyle().ItemSpacing.x) * 0.5f;
    CurveSeries torque[2] = {{phase.data(), L.torque_Nm.mean.data(), L.torque_Nm.sd.data(), nl,
                              color::kLeft, "left", 2.0f, false},
                             {phase.data(), R.torque_Nm.mean.data(), R.torque_Nm.sd.data(), nr,
                              color::kRight, "right", 2.0f, false}};
    CurvePlotSpec ts;
    ts.id = "##stride_torque";
    ts.title = "Torque [N·m]";
    ts.y_min = -5;
    ts.y_max = 5;
    CurvePlot(ts, torque, ImVec2(w, avail.y));
    ImGui::SameLine();
    CurveSeries power[2] = {{phase.data(), L.power_W.mean.data(), L.power_W.sd.data(), nl,
                             color::kLeft, "left", 2.0f, false},
                            {phase.data(), R.power_W.mean.data(), R.power_W.sd.data(), nr,
                             color::kRight, "right", 2.0f, false}};
    CurvePlotSpec ps = ts;
    ps.id = "##stride_power";
    ps.title = "Power [W]";
    ps.y_min = -10;
    ps.y_max = 10;
    CurvePlot(ps, power, ImVec2(w, avail.y));
  }
  ImGui::End();
}

}  // namespace exotune::ui
