// [SECTION] index: decimation | axes | time plots | curve plots
#include <imgui.h>
#include <imgui_internal.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exotune/ui/plot.hpp>
#include <exotune/ui/theme.hpp>

namespace exotune::ui {

// [SECTION] Decimation

void DecimateToColumns(const TraceBuffer& buf, Channel channel, double t0_s, double t1_s,
                       int columns, std::vector<ColumnSpan>* out) {
  out->assign(static_cast<std::size_t>(std::max(columns, 0)), ColumnSpan{});
  if (columns <= 0 || buf.size() == 0 || !(t1_s > t0_s)) return;
  const double per_col = (t1_s - t0_s) / columns;
  std::size_t i = buf.LowerBound(t0_s);
  const std::size_t n = buf.size();
  for (int c = 0; c < columns && i < n; ++c) {
    const double col_end = t0_s + per_col * (c + 1);
    ColumnSpan& s = (*out)[static_cast<std::size_t>(c)];
    while (i < n && buf.time(i) < col_end) {
      const float v = buf.value(channel, i);
      if (std::isfinite(v)) {
        if (!s.valid) {
          s.min = s.max = s.first = v;
          s.valid = true;
        } else {
          s.min = std::min(s.min, v);
          s.max = std::max(s.max, v);
        }
        s.last = v;
      }
      ++i;
    }
  }
}

double NiceStep(double range, int target) {
  if (!(range > 0) || target < 1) return 1.0;
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0;
  return nice * mag;
}

namespace {

// [SECTION] Axes

constexpr ImU32 kPlotBg = color::Rgb(0xFFFFFF);
constexpr ImU32 kGrid = color::Rgb(0xE4E4E4);
constexpr ImU32 kZero = color::Rgb(0xA8A8A8);
constexpr ImU32 kFrame = color::Rgb(0xB4B4B4);
constexpr ImU32 kTick = color::Rgb(0x505050);
constexpr ImU32 kChangeLine = color::kReddishPurple;

void FormatTick(char* buf, std::size_t n, double v, double step) {
  if (std::fabs(v) < step * 1e-6) v = 0.0;
  const int dec = step >= 1.0 ? 0 : step >= 0.1 ? 1 : step >= 0.01 ? 2 : 3;
  std::snprintf(buf, n, "%.*f", dec, v);
}

// Fit [lo, hi] to the data, keep at least the span [min_lo, min_hi], round to ticks.
void FitRange(double data_lo, double data_hi, double min_lo, double min_hi, double* lo, double* hi,
              double* step) {
  double a = std::min(data_lo, min_lo), b = std::max(data_hi, min_hi);
  if (!(b > a)) {
    a -= 1;
    b += 1;
  }
  *step = NiceStep(b - a, 4);
  *lo = std::floor(a / *step) * *step;
  *hi = std::ceil(b / *step) * *step;
}

struct Frame {
  ImRect plot;  // data area
  double x0, x1, y0, y1;
  float X(double x) const {
    return static_cast<float>(plot.Min.x + (x - x0) / (x1 - x0) * plot.GetWidth());
  }
  float Y(double y) const {
    return static_cast<float>(plot.Max.y - (y - y0) / (y1 - y0) * plot.GetHeight());
  }
};

// Title on the left, legend entries to its right, on one line.
void TitleAndLegend(ImDrawList* dl, ImVec2 pos, float width, const char* title,
                    const char* const* labels, const ImU32* colors, const bool* dashed, int n) {
  ImGui::PushFont(Font(FontRole::kBold));
  dl->AddText(pos, ImGui::GetColorU32(ImGuiCol_Text), title);
  float x = pos.x + ImGui::CalcTextSize(title).x + 14.0f;
  ImGui::PopFont();
  const float lh = ImGui::GetTextLineHeight();
  const float right = pos.x + width;
  for (int i = 0; i < n; ++i) {
    if (!labels[i] || !*labels[i]) continue;
    const float tw = ImGui::CalcTextSize(labels[i]).x;
    if (x + 22 + tw > right) break;
    const float y = pos.y + lh * 0.5f;
    if (dashed && dashed[i]) {
      dl->AddLine(ImVec2(x, y), ImVec2(x + 7, y), colors[i], 2.5f);
      dl->AddLine(ImVec2(x + 11, y), ImVec2(x + 18, y), colors[i], 2.5f);
    } else {
      dl->AddLine(ImVec2(x, y), ImVec2(x + 18, y), colors[i], 2.5f);
    }
    dl->AddText(ImVec2(x + 22, pos.y), kTick, labels[i]);
    x += 22 + tw + 12;
  }
}

void YAxis(ImDrawList* dl, const Frame& f, double step) {
  char buf[32];
  const float lh = ImGui::GetTextLineHeight();
  for (double v = f.y0; v <= f.y1 + step * 0.01; v += step) {
    const float y = f.Y(v);
    const bool zero = std::fabs(v) < step * 1e-6;
    // Grid lines as 1-px rectangles: crisp, and no anti-aliasing fringe to rasterise.
    const float yi = std::floor(y);
    dl->AddRectFilled(ImVec2(f.plot.Min.x, yi), ImVec2(f.plot.Max.x, yi + 1), zero ? kZero : kGrid);
    FormatTick(buf, sizeof buf, v, step);
    const float tw = ImGui::CalcTextSize(buf).x;
    const float ty = std::clamp(y - lh * 0.5f, f.plot.Min.y - lh * 0.5f, f.plot.Max.y - lh * 0.5f);
    dl->AddText(ImVec2(f.plot.Min.x - tw - 4, ty), kTick, buf);
  }
}

void DashedPolyline(ImDrawList* dl, const ImVec2* p, int n, ImU32 col, float thickness) {
  constexpr float kOn = 6.0f, kOff = 4.0f;
  float phase = 0.0f;
  bool on = true;
  for (int i = 0; i + 1 < n; ++i) {
    ImVec2 a = p[i];
    const ImVec2 b = p[i + 1];
    float len = std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y));
    while (len > 0.0f) {
      const float left = (on ? kOn : kOff) - phase;
      const float step = std::min(left, len);
      const float t = step / len;
      const ImVec2 c(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t);
      if (on) dl->AddLine(a, c, col, thickness);
      a = c;
      len -= step;
      phase += step;
      if (phase >= (on ? kOn : kOff) - 1e-4f) {
        phase = 0.0f;
        on = !on;
      }
    }
  }
}

}  // namespace

// [SECTION] Time plots

PlotInteraction TimePlot(const TraceBuffer& buf, const TimePlotSpec& spec,
                         std::span<const TraceSeries> series, const ImVec2& size) {
  PlotInteraction result;
  ImGuiWindow* window = ImGui::GetCurrentWindow();
  if (window->SkipItems) return result;
  ImDrawList* dl = window->DrawList;
  const ImVec2 pos = ImGui::GetCursorScreenPos();
  const float lh = ImGui::GetTextLineHeight();
  const float left_margin = 44.0f, right_margin = 6.0f;
  const float bottom_margin = spec.show_time_labels ? lh + 2.0f : 3.0f;
  const ImRect total(pos, ImVec2(pos.x + size.x, pos.y + size.y));
  const ImGuiID id = ImGui::GetID(spec.id);
  ImGui::ItemSize(total);
  if (!ImGui::ItemAdd(total, id)) return result;

  Frame f;
  f.plot = ImRect(ImVec2(total.Min.x + left_margin, total.Min.y + lh + 3.0f),
                  ImVec2(total.Max.x - right_margin, total.Max.y - bottom_margin));
  f.x0 = spec.t0_s;
  f.x1 = spec.t1_s > spec.t0_s ? spec.t1_s : spec.t0_s + 1.0;
  const int columns = std::max(1, static_cast<int>(f.plot.GetWidth()));

  // Decimate every series once; the columns give both the range and the geometry.
  static std::vector<std::vector<ColumnSpan>> cols;
  if (cols.size() < series.size()) cols.resize(series.size());
  double lo = INFINITY, hi = -INFINITY;
  for (std::size_t s = 0; s < series.size(); ++s) {
    DecimateToColumns(buf, series[s].channel, f.x0, f.x1, columns, &cols[s]);
    for (const auto& c : cols[s]) {
      if (!c.valid) continue;
      lo = std::min(lo, c.min * series[s].scale);
      hi = std::max(hi, c.max * series[s].scale);
    }
  }
  double step = 1.0;
  if (spec.auto_y && std::isfinite(lo)) {
    FitRange(lo, hi, spec.y_min, spec.y_max, &f.y0, &f.y1, &step);
  } else {
    f.y0 = spec.y_min;
    f.y1 = spec.y_max;
    step = NiceStep(f.y1 - f.y0, 4);
  }

  // Title and legend.
  std::array<const char*, 16> labels{};
  std::array<ImU32, 16> colors{};
  const int nl = static_cast<int>(std::min<std::size_t>(series.size(), labels.size()));
  for (int i = 0; i < nl; ++i) {
    labels[static_cast<std::size_t>(i)] = series[static_cast<std::size_t>(i)].label;
    colors[static_cast<std::size_t>(i)] = series[static_cast<std::size_t>(i)].color;
  }
  TitleAndLegend(dl, total.Min, size.x, spec.title, labels.data(), colors.data(), nullptr, nl);

  // Frame, grid, ticks.
  dl->AddRectFilled(f.plot.Min, f.plot.Max, kPlotBg);
  YAxis(dl, f, step);
  const double tstep = NiceStep(f.x1 - f.x0, 5);
  char tb[32];
  for (double t = std::ceil((f.x0 - spec.now_s) / tstep) * tstep + spec.now_s; t <= f.x1 + 1e-9;
       t += tstep) {
    const float x = f.X(t);
    const float xi = std::floor(x);
    dl->AddRectFilled(ImVec2(xi, f.plot.Min.y), ImVec2(xi + 1, f.plot.Max.y), kGrid);
    if (spec.show_time_labels) {
      const double rel = t - spec.now_s;
      if (std::fabs(rel) < tstep * 1e-3)
        std::snprintf(tb, sizeof tb, "now");
      else
        std::snprintf(tb, sizeof tb, "%.0f s", rel);
      const float tw = ImGui::CalcTextSize(tb).x;
      const float tx = std::clamp(x - tw * 0.5f, f.plot.Min.x, f.plot.Max.x - tw);
      dl->AddText(ImVec2(tx, f.plot.Max.y + 1.0f), kTick, tb);
    }
  }

  dl->PushClipRect(f.plot.Min, f.plot.Max, true);
  // Markers: parameter changes as labelled lines, heel strikes as ticks at the bottom.
  if (spec.markers) {
    for (const auto& m : *spec.markers) {
      if (m.t_s < f.x0 || m.t_s > f.x1) continue;
      const float x = f.X(m.t_s);
      if (m.kind == TraceMarker::Kind::kParamChange || m.kind == TraceMarker::Kind::kEvent) {
        if (!spec.param_changes) continue;
        dl->AddLine(ImVec2(x, f.plot.Min.y), ImVec2(x, f.plot.Max.y), kChangeLine, 1.5f);
        if (!m.label.empty())
          dl->AddText(ImVec2(x + 3, f.plot.Min.y + 1), kChangeLine, m.label.c_str());
      } else if (spec.heel_strikes) {
        const bool left = m.kind == TraceMarker::Kind::kHeelStrikeLeft;
        const float y1 = f.plot.Max.y, y0 = y1 - (left ? 9.0f : 6.0f);
        const float xi = std::floor(x);
        dl->AddRectFilled(ImVec2(xi - 1, y0), ImVec2(xi + 1, y1),
                          left ? color::kLeft : color::kRight);
      }
    }
  }
  // Series: per column one pixel-wide bar from min to max, stretched to meet the
  // previous column's last value so the trace stays joined. Two triangles a column and
  // no anti-aliasing fringe: on llvmpipe this costs about a third of an anti-aliased
  // polyline through the same points (STACK.md: rasterising is the cost).
  for (std::size_t s = 0; s < series.size(); ++s) {
    const auto& sc = cols[s];
    const double k = series[s].scale;
    const float half = 0.5f * series[s].thickness;
    const ImU32 col = series[s].color;
    // Runs of identical bars (a flat signal) merge into one rectangle.
    bool have_prev = false, pending = false;
    float prev_y = 0.0f;
    ImVec2 p0, p1;
    auto flush = [&] {
      if (pending) dl->AddRectFilled(p0, p1, col);
      pending = false;
    };
    for (int c = 0; c < columns; ++c) {
      const ColumnSpan& cs = sc[static_cast<std::size_t>(c)];
      if (!cs.valid) {
        flush();
        have_prev = false;  // a gap in the data stays a gap
        continue;
      }
      float top = f.Y(cs.max * k), bottom = f.Y(cs.min * k);
      if (have_prev) {
        top = std::min(top, prev_y);
        bottom = std::max(bottom, prev_y);
      }
      const float x = f.plot.Min.x + static_cast<float>(c);
      const ImVec2 a(x, std::floor(top - half)), b(x + 1.0f, std::ceil(bottom + half));
      if (pending && a.y == p0.y && b.y == p1.y) {
        p1.x = b.x;
      } else {
        flush();
        p0 = a;
        p1 = b;
        pending = true;
      }
      prev_y = f.Y(cs.last * k);
      have_prev = true;
    }
    flush();
  }
  dl->PopClipRect();
  dl->AddRect(f.plot.Min, f.plot.Max, kFrame);

  // Interaction: hover readout, wheel zoom, drag pan.
  bool hovered = false, held = false;
  ImGui::ButtonBehavior(f.plot, id, &hovered, &held, ImGuiButtonFlags_MouseButtonLeft);
  result.hovered = hovered;
  const ImGuiIO& io = ImGui::GetIO();
  if (hovered) result.wheel = io.MouseWheel;
  if (held) result.drag_dt_s = -io.MouseDelta.x * (f.x1 - f.x0) / f.plot.GetWidth();
  if (hovered && !held && f.plot.Contains(io.MousePos)) {
    const int c = std::clamp(static_cast<int>(io.MousePos.x - f.plot.Min.x), 0, columns - 1);
    dl->AddLine(ImVec2(io.MousePos.x, f.plot.Min.y), ImVec2(io.MousePos.x, f.plot.Max.y), kTick);
    ImGui::BeginTooltip();
    const double t = f.x0 + (c + 0.5) * (f.x1 - f.x0) / columns - spec.now_s;
    ImGui::Text("%.2f s", t);
    for (std::size_t s = 0; s < series.size(); ++s) {
      const ColumnSpan& cs = cols[s][static_cast<std::size_t>(c)];
      if (!cs.valid) continue;
      ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(series[s].color), "%s  %.2f",
                         series[s].label, cs.last * series[s].scale);
    }
    ImGui::EndTooltip();
  }
  return result;
}

// [SECTION] Curve plots

void CurvePlot(const CurvePlotSpec& spec, std::span<const CurveSeries> series, const ImVec2& size) {
  ImGuiWindow* window = ImGui::GetCurrentWindow();
  if (window->SkipItems) return;
  ImDrawList* dl = window->DrawList;
  const ImVec2 pos = ImGui::GetCursorScreenPos();
  const float lh = ImGui::GetTextLineHeight();
  const ImRect total(pos, ImVec2(pos.x + size.x, pos.y + size.y));
  ImGui::ItemSize(total);
  if (!ImGui::ItemAdd(total, ImGui::GetID(spec.id))) return;
  Frame f;
  const float top = spec.legend || spec.title[0] ? lh + 3.0f : 2.0f;
  f.plot = ImRect(ImVec2(total.Min.x + 44.0f, total.Min.y + top),
                  ImVec2(total.Max.x - 6.0f, total.Max.y - lh - 2.0f));
  f.x0 = spec.x_min;
  f.x1 = spec.x_max;
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& s : series) {
    for (int i = 0; i < s.n; ++i) {
      const double sd = s.sd ? s.sd[i] : 0.0;
      if (!std::isfinite(s.y[i])) continue;
      lo = std::min(lo, s.y[i] - sd);
      hi = std::max(hi, s.y[i] + sd);
    }
  }
  double step = 1.0;
  if (std::isfinite(lo))
    FitRange(lo, hi, spec.y_min, spec.y_max, &f.y0, &f.y1, &step);
  else
    FitRange(spec.y_min, spec.y_max, spec.y_min, spec.y_max, &f.y0, &f.y1, &step);

  std::array<const char*, 8> labels{};
  std::array<ImU32, 8> colors{};
  std::array<bool, 8> dashed{};
  const int nl = static_cast<int>(std::min<std::size_t>(series.size(), labels.size()));
  for (int i = 0; i < nl; ++i) {
    const auto u = static_cast<std::size_t>(i);
    labels[u] = spec.legend ? series[u].label : nullptr;
    colors[u] = series[u].color;
    dashed[u] = series[u].dashed;
  }
  TitleAndLegend(dl, total.Min, size.x, spec.title, labels.data(), colors.data(), dashed.data(),
                 nl);
  dl->AddRectFilled(f.plot.Min, f.plot.Max, kPlotBg);
  YAxis(dl, f, step);
  const double xstep = NiceStep((f.x1 - f.x0) * spec.x_scale, 4) / spec.x_scale;
  char tb[32];
  for (double x = f.x0; x <= f.x1 + 1e-9; x += xstep) {
    const float px = f.X(x);
    const float pxi = std::floor(px);
    dl->AddRectFilled(ImVec2(pxi, f.plot.Min.y), ImVec2(pxi + 1, f.plot.Max.y), kGrid);
    std::snprintf(tb, sizeof tb, "%.0f", x * spec.x_scale);
    const float tw = ImGui::CalcTextSize(tb).x;
    dl->AddText(ImVec2(std::clamp(px - tw * 0.5f, f.plot.Min.x - 4, f.plot.Max.x - tw + 4),
                       f.plot.Max.y + 1.0f),
                kTick, tb);
  }
  if (spec.x_label && *spec.x_label)
    dl->AddText(ImVec2(total.Min.x, f.plot.Max.y + 1.0f), kTick, spec.x_label);
  dl->PushClipRect(f.plot.Min, f.plot.Max, true);
  static std::vector<ImVec2> pts;
  for (const auto& s : series) {  // bands first, under every line
    if (!s.sd) continue;
    const ImU32 band = (s.color & 0x00FFFFFF) | (0x38u << 24);
    for (int i = 0; i + 1 < s.n; ++i) {
      const float xa = f.X(s.x[i]), xb = f.X(s.x[i + 1]);
      dl->AddQuadFilled(
          ImVec2(xa, f.Y(s.y[i] + s.sd[i])), ImVec2(xb, f.Y(s.y[i + 1] + s.sd[i + 1])),
          ImVec2(xb, f.Y(s.y[i + 1] - s.sd[i + 1])), ImVec2(xa, f.Y(s.y[i] - s.sd[i])), band);
    }
  }
  for (const auto& s : series) {
    pts.clear();
    for (int i = 0; i < s.n; ++i)
      if (std::isfinite(s.y[i])) pts.push_back(ImVec2(f.X(s.x[i]), f.Y(s.y[i])));
    if (s.dashed)
      DashedPolyline(dl, pts.data(), static_cast<int>(pts.size()), s.color, s.thickness);
    else
      dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), s.color, 0, s.thickness);
  }
  dl->PopClipRect();
  dl->AddRect(f.plot.Min, f.plot.Max, kFrame);
}

}  // namespace exotune::ui
