// [SECTION] index: view state | parameter text | shortcuts | layout
#include <imgui.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <exotune/ui/automation.hpp>
#include <exotune/ui/views.hpp>
#include <string>

#include "view_common.hpp"

namespace exotune::ui {

using controller::kParamCount;
using controller::kParamTable;
using controller::ParamSide;

// [SECTION] View state

ViewState::ViewState() {
  for (std::size_t i = 0; i < kParamCount; ++i)
    pair_locked[i] = kParamTable[i].side == ParamSide::kLeft;
}

// [SECTION] Parameter text

std::string ParamTitle(ParamId id) {
  const auto& s = controller::Spec(id);
  std::string_view d = s.doc;
  const auto colon = d.find(':');
  std::string t(colon == std::string_view::npos ? d : d.substr(0, colon));
  if (s.side != ParamSide::kBoth) {
    for (const char* suffix : {", left hip", ", right hip", ", left", ", right"}) {
      const std::string sf(suffix);
      if (t.size() > sf.size() && t.compare(t.size() - sf.size(), sf.size(), sf) == 0) {
        t.resize(t.size() - sf.size());
        break;
      }
    }
  }
  return t;
}

std::string ParseParamEntry(ParamId id, const char* text, double* si) {
  const auto& s = controller::Spec(id);
  std::string_view t(text);
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
  double shown = 0.0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), shown);
  if (r.ec == std::errc::result_out_of_range) return "refused: not a finite number";
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size())
    return "refused: not a number";
  const double value = shown / s.display_scale;
  char b[96];
  switch (controller::ValidateParam(id, value)) {
    case controller::ParamError::kOk:
      *si = value;
      return {};
    case controller::ParamError::kNonFinite:
      return "refused: not a finite number";
    case controller::ParamError::kBelowMin:
      std::snprintf(b, sizeof b, "refused: below minimum %.*f %.*s", s.decimals,
                    s.min * s.display_scale, static_cast<int>(s.display_unit.size()),
                    s.display_unit.data());
      return b;
    case controller::ParamError::kAboveMax:
      std::snprintf(b, sizeof b, "refused: above maximum %.*f %.*s", s.decimals,
                    s.max * s.display_scale, static_cast<int>(s.display_unit.size()),
                    s.display_unit.data());
      return b;
    case controller::ParamError::kInconsistent:
      break;
  }
  return "refused";
}

// [SECTION] Shortcuts

void HandleShortcuts(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  const ImGuiIO& io = ImGui::GetIO();
  // The stop acts whatever has focus, even a text field.
  if (ImGui::IsKeyPressed(key::kEscape, false)) out.Push(intent::EStop{});
  if (ImGui::IsKeyPressed(key::kF1 + 4, false)) out.Push(intent::StartAssistance{});
  if (ImGui::IsKeyPressed(key::kF1 + 5, false)) out.Push(intent::StopAssistance{});
  if (ImGui::IsKeyPressed(key::kF1 + 8, false)) {
    vs.traces_paused = !vs.traces_paused;
    vs.traces_paused_at_s = m.now_s;
    vs.traces_pan_s = 0.0;
  }
  if (io.KeyCtrl && (ImGui::IsKeyPressed(key::kUp) || ImGui::IsKeyPressed(key::kDown))) {
    const double d = ImGui::IsKeyPressed(key::kUp) ? 0.01 : -0.01;
    const double t =
        std::clamp(std::round((m.assistance.loa_target + d) * 100.0) / 100.0, 0.0, 1.0);
    vs.loa_target_edit = t;
    out.Push(intent::SetLoaTarget{t, vs.ramp_rate_edit});
  }
  if (io.KeyCtrl &&
      (ImGui::IsKeyPressed(key::kEnter, false) || ImGui::IsKeyPressed(key::kKeypadEnter, false))) {
    if (m.params.DraftChanges() > 0) out.Push(intent::ApplyDraft{std::string(vs.note.data())});
  }
  if (io.KeyCtrl && ImGui::IsKeyPressed(key::kBackspace, false) && m.params.DraftChanges() > 0)
    out.Push(intent::DiscardDraft{});
}

// [SECTION] Layout

namespace detail {
Layout ComputeLayout(float w, float h, float scale) {
  Layout l;
  const float bar = std::round(60.0f * scale);
  const float left = std::round(w * 0.235f);
  const float right = std::round(w * 0.42f);
  const float center = w - left - right;
  const float body = h - bar;
  l.device = {0, 0, w, bar};
  const float part_h = std::round(body * 0.30f), assist_h = std::round(body * 0.44f);
  l.participant = {0, bar, left, part_h};
  l.assistance = {0, bar + part_h, left, assist_h};
  l.log = {0, bar + part_h + assist_h, left, body - part_h - assist_h};
  const float traces_h = std::round(body * 0.60f);
  l.traces = {left, bar, center, traces_h};
  l.stride = {left, bar + traces_h, center, body - traces_h};
  const float params_h = std::round(body * 0.60f);
  l.parameters = {left + center, bar, right, params_h};
  l.preview = {left + center, bar + params_h, right, body - params_h};
  return l;
}

bool BeginPanel(const char* title, const Rect& r, bool title_bar) {
  ImGui::SetNextWindowPos(ImVec2(r.x, r.y), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(r.w, r.h), ImGuiCond_Always);
  ImGuiWindowFlags f = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                       ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings |
                       ImGuiWindowFlags_NoBringToFrontOnFocus;
  if (!title_bar) f |= ImGuiWindowFlags_NoTitleBar;
  return ImGui::Begin(title, nullptr, f);
}

std::string Clock(double t_s) {
  if (!std::isfinite(t_s) || t_s < 0) t_s = 0;
  const long s = static_cast<long>(t_s);
  char b[32];
  std::snprintf(b, sizeof b, "%02ld:%02ld", s / 60, s % 60);
  return b;
}
}  // namespace detail

void DrawConsole(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  const ImGuiIO& io = ImGui::GetIO();
  const detail::Layout l = detail::ComputeLayout(io.DisplaySize.x, io.DisplaySize.y, vs.font_scale);
  detail::g_layout = l;
  DrawDeviceBar(m, vs, out);
  DrawParticipantPanel(m, vs, out);
  DrawAssistancePanel(m, vs, out);
  DrawLogPanel(m, vs, out);
  DrawTracesPanel(m, vs, out);
  DrawStridePanel(m, vs, out);
  DrawParametersPanel(m, vs, out);
  DrawPreviewPanel(m, vs, out);
  HandleShortcuts(m, vs, out);
}

namespace detail {
Layout g_layout = ComputeLayout(1280, 800, 1.0f);
}

}  // namespace exotune::ui
