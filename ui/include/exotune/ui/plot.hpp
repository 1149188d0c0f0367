// Our plot widget, on ImDrawList (ImPlot is not packaged in Debian; STYLE.md R12).
//
// Time plots read a TraceBuffer in place (no per-frame copy) and decimate it to the
// plot's pixel columns: per column the min and the max of the samples falling in it,
// drawn as one vertical span joined to its neighbours, so a 60 s window at 250 Hz
// (15 000 samples) costs about two vertices per column and no spike is lost.
// STACK.md: llvmpipe rasterising anti-aliased polylines is the cost, not ImGui.
//
// Curve plots draw short arrays (phase-averaged curves) with optional ±SD bands.
// Both draw a title with units, a legend, axes with "nice" ticks, and markers.
#pragma once

#include <cstdint>
#include <exotune/ui/model.hpp>
#include <span>
#include <vector>

struct ImVec2;

namespace exotune::ui {

// [SECTION] Decimation (pure, tested)

struct ColumnSpan {
  float min = 0.0f, max = 0.0f;  // over the samples in the column
  float first = 0.0f, last = 0.0f;
  bool valid = false;  // false: no sample falls in this column
};

// Decimate `channel` over [t0_s, t1_s) into `columns` equal time columns.
// `out` is resized to `columns` (reuse it across frames: it then never allocates).
void DecimateToColumns(const TraceBuffer& buf, Channel channel, double t0_s, double t1_s,
                       int columns, std::vector<ColumnSpan>* out);

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` ticks.
double NiceStep(double range, int target);

// [SECTION] Time plots over the trace buffer

struct TraceSeries {
  Channel channel = Channel::kHipLeft;
  double scale = 1.0;  // SI -> display units
  std::uint32_t color = 0xFFFFFFFF;
  const char* label = "";
  float thickness = 1.5f;
};

struct TimePlotSpec {
  const char* id = "plot";
  const char* title = "";            // with units, e.g. "Exo torque [N·m]"
  double t0_s = 0.0, t1_s = 10.0;    // visible window (device time)
  double now_s = 0.0;                // tick labels are relative to this ("-5 s")
  bool auto_y = true;                // fit the visible data (with a minimum span)
  double y_min = -1.0, y_max = 1.0;  // fixed range, or the minimum span when auto
  bool show_time_labels = true;
  bool heel_strikes = false;  // ticks along the bottom, coloured by side
  bool param_changes = true;  // vertical lines with labels
  const std::vector<TraceMarker>* markers = nullptr;
};

struct PlotInteraction {
  bool hovered = false;
  float wheel = 0.0f;      // mouse wheel over the plot (zoom)
  double drag_dt_s = 0.0;  // dragged by this much time this frame (pan)
};

PlotInteraction TimePlot(const TraceBuffer& buf, const TimePlotSpec& spec,
                         std::span<const TraceSeries> series, const ImVec2& size);

// [SECTION] Curve plots (phase-averaged, short arrays)

struct CurveSeries {
  const float* x = nullptr;
  const float* y = nullptr;
  const float* sd = nullptr;  // optional: a ±sd band
  int n = 0;
  std::uint32_t color = 0xFFFFFFFF;
  const char* label = "";
  float thickness = 1.5f;
  bool dashed = false;
};

struct CurvePlotSpec {
  const char* id = "curve";
  const char* title = "";
  const char* x_label = "%";  // drawn under the y axis labels: keep it short
  double x_min = 0.0, x_max = 1.0;
  double x_scale = 100.0;            // x display (0..1 -> %)
  double y_min = -1.0, y_max = 1.0;  // minimum span; widened to the data
  bool legend = true;
};

void CurvePlot(const CurvePlotSpec& spec, std::span<const CurveSeries> series, const ImVec2& size);

}  // namespace exotune::ui
