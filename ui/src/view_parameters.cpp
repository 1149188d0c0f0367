// The parameters panel: the table of the law grouped by layer, edited as a draft.
//
// [SECTION] index: row | header (draft, note, apply) | table | detail strip
//
// Every row: the parameter's name in words (meaning, unit, bounds and default in its
// tooltip and in the detail strip), a slider over the table's bounds, a numeric entry
// that refuses out-of-range or non-finite values with the bound shown, the unit. Left
// and right twins show as one row while locked together (the default when their values
// agree); "L|R" splits them. Rows that differ from what the device runs are tinted.
#include <imgui.h>
#include <imgui_internal.h>

#include <cmath>
#include <cstdio>
#include <exotune/ui/automation.hpp>
#include <exotune/ui/views.hpp>

#include "view_common.hpp"

namespace exotune::ui {

using controller::kParamCount;
using controller::kParamTable;
using controller::ParamGroup;
using controller::ParamSide;
using controller::ParamSpec;

namespace {

void FormatValue(char* b, std::size_t n, const ParamSpec& s, double si) {
  std::snprintf(b, n, "%.*f", s.decimals, si * s.display_scale);
}

std::string Unit(const ParamSpec& s) {
  return s.display_unit == "1" ? std::string("") : std::string(s.display_unit);
}

void ParamTooltip(const ConsoleModel& m, ParamId id) {
  const auto& s = controller::Spec(id);
  char a[32], d[32], lo[32], hi[32], def[32];
  FormatValue(a, sizeof a, s, m.params.applied[id]);
  FormatValue(d, sizeof d, s, m.params.draft[id]);
  FormatValue(lo, sizeof lo, s, s.min);
  FormatValue(hi, sizeof hi, s, s.max);
  FormatValue(def, sizeof def, s, s.default_value);
  ImGui::BeginTooltip();
  ImGui::PushTextWrapPos(ImGui::GetFontSize() * 26.0f);
  ImGui::PushFont(Font(FontRole::kBold));
  ImGui::TextUnformatted(s.name.data(), s.name.data() + s.name.size());
  ImGui::PopFont();
  ImGui::TextUnformatted(s.doc.data(), s.doc.data() + s.doc.size());
  const std::string u = Unit(s);
  ImGui::Text("Range %s to %s %s, default %s", lo, hi, u.c_str(), def);
  ImGui::Text("Device runs %s, draft %s", a, d);
  ImGui::TextUnformatted(s.live ? "May change while assisting."
                                : "Changes only while assistance is stopped.");
  ImGui::PopTextWrapPos();
  ImGui::EndTooltip();
}

// One row: a parameter, or a locked left/right pair (edits go to both).
void Row(const ConsoleModel& m, ViewState& vs, UiIntents& out, ParamId id, bool pair_row,
         const char* side_tag) {
  const auto& s = controller::Spec(id);
  const auto i = static_cast<std::size_t>(id);
  const ParamId twin = controller::Twin(id);
  const bool changed = m.params.draft[id] != m.params.applied[id] ||
                       (pair_row && m.params.draft[twin] != m.params.applied[twin]);
  ImGui::TableNextRow();
  if (changed) ImGui::TableSetBgColor(ImGuiTableBgTarget_RowBg0, color::kDraftRow);
  ImGui::PushID(static_cast<int>(i));

  // Name.
  ImGui::TableSetColumnIndex(0);
  ImGui::AlignTextToFramePadding();
  std::string title = ParamTitle(id);
  if (side_tag) title += side_tag;
  ImGui::TextUnformatted(title.c_str());
  if (ImGui::IsItemHovered()) {
    vs.focused_param = static_cast<int>(i);
    ParamTooltip(m, id);
  }
  ImGui::TableSetColumnIndex(1);
  if (s.side == ParamSide::kLeft) {
    const std::size_t li = i;
    char lock[48];
    std::snprintf(lock, sizeof lock, "%s##lock.%.*s", vs.pair_locked[li] ? "L=R" : "L|R",
                  static_cast<int>(s.name.size()), s.name.data());
    ImGui::PushStyleVar(ImGuiStyleVar_FramePadding, ImVec2(2, 3));
    if (Button(lock, -1.0f)) {
      vs.pair_locked[li] = !vs.pair_locked[li];
      // Locking makes the right side follow the left.
      if (vs.pair_locked[li] && m.params.draft[twin] != m.params.draft[id])
        out.Push(intent::SetDraftParam{twin, m.params.draft[id]});
    }
    ImGui::PopStyleVar();
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip(vs.pair_locked[li] ? "Left and right are edited together: click to split"
                                           : "Left and right are separate: click to lock "
                                             "(right takes the left value)");
  }

  // Slider over the bounds, in display units.
  auto emit = [&](double si) {
    out.Push(intent::SetDraftParam{id, si});
    if (pair_row) out.Push(intent::SetDraftParam{twin, si});
  };
  ImGui::TableSetColumnIndex(2);
  double shown = m.params.draft[id] * s.display_scale;
  // The slider shows where the value sits between the bounds; the entry beside it
  // shows the number (two numbers side by side read as a contradiction).
  char label[80];
  std::snprintf(label, sizeof label, "##slider %.*s", static_cast<int>(s.name.size()),
                s.name.data());
  ImGui::SetNextItemWidth(-1);
  const bool moved = SliderDouble(label, &shown, s.min * s.display_scale, s.max * s.display_scale,
                                  " ", ImGuiSliderFlags_NoInput);
  if (moved) {
    // Round to the displayed precision so the draft holds what the clinician saw.
    const double q = std::pow(10.0, s.decimals);
    const double si = std::round(shown * q) / q / s.display_scale;
    if (controller::ValidateParam(id, si) == controller::ParamError::kOk) emit(si);
  }
  if (ImGui::IsItemActive() || ImGui::IsItemHovered()) vs.focused_param = static_cast<int>(i);

  // Entry: refused values stay in the field, red, with the bound.
  ImGui::TableSetColumnIndex(3);
  ParamField& f = vs.fields[i];
  std::snprintf(label, sizeof label, "##%.*s", static_cast<int>(s.name.size()), s.name.data());
  const ImGuiID eid = ImGui::GetID(label);
  if (ImGui::GetActiveID() != eid && f.error.empty())
    FormatValue(f.text.data(), f.text.size(), s, m.params.draft[id]);
  if (!f.error.empty()) {
    ImGui::PushStyleColor(ImGuiCol_FrameBg, color::Rgb(0xFDE2E0));
    ImGui::PushStyleColor(ImGuiCol_Border, color::kFault);
  }
  ImGui::SetNextItemWidth(-1);
  const bool done =
      InputText(label, f.text.data(), f.text.size(), 0.0f, ImGuiInputTextFlags_AutoSelectAll);
  if (!f.error.empty()) ImGui::PopStyleColor(2);
  if (ImGui::IsItemActive()) vs.focused_param = static_cast<int>(i);
  if (done) {
    double si = 0.0;
    f.error = ParseParamEntry(id, f.text.data(), &si);
    if (f.error.empty()) emit(si);
  }

  // Unit.
  ImGui::TableSetColumnIndex(4);
  ImGui::AlignTextToFramePadding();
  ImGui::TextDisabled("%s", Unit(s).c_str());

  if (!f.error.empty()) {
    // The refusal spans the row (the cell would clip it), with the value kept.
    ImGui::TableNextRow();
    ImGui::TableSetBgColor(ImGuiTableBgTarget_RowBg0, color::Rgb(0xFDE2E0));
    ImGui::TableSetColumnIndex(0);
    char kept[32], line[160];
    FormatValue(kept, sizeof kept, s, m.params.draft[id]);
    std::snprintf(line, sizeof line, "%s; kept %s", f.error.c_str(), kept);
    const ImVec2 p = ImGui::GetCursorScreenPos();
    ImGui::PushClipRect(ImVec2(p.x, p.y), ImVec2(p.x + ImGui::GetWindowWidth(), p.y + 40), false);
    ColoredText(color::kFault, line);
    ImGui::PopClipRect();
  }
  ImGui::PopID();
}

void DetailStrip(const ConsoleModel& m, const ViewState& vs) {
  if (vs.focused_param < 0 || vs.focused_param >= static_cast<int>(kParamCount)) {
    ImGui::TextDisabled("Point at a parameter for its meaning, bounds and default.");
    ImGui::TextDisabled("Edits are a draft: preview below, then Apply.");
    return;
  }
  const auto id = static_cast<ParamId>(vs.focused_param);
  const auto& s = controller::Spec(id);
  char a[32], lo[32], hi[32], def[32];
  FormatValue(a, sizeof a, s, m.params.applied[id]);
  FormatValue(lo, sizeof lo, s, s.min);
  FormatValue(hi, sizeof hi, s, s.max);
  FormatValue(def, sizeof def, s, s.default_value);
  const std::string_view doc = s.doc;
  const auto colon = doc.find(':');
  const std::string meaning(colon == std::string_view::npos ? doc : doc.substr(colon + 2));
  ImGui::PushTextWrapPos(0.0f);
  ImGui::PushFont(Font(FontRole::kBold));
  ImGui::TextUnformatted(ParamTitle(id).c_str());
  ImGui::PopFont();
  ImGui::SameLine();
  ImGui::TextDisabled("%.*s", static_cast<int>(s.name.size()), s.name.data());
  ImGui::TextUnformatted(meaning.c_str());
  ImGui::TextDisabled("Range %s to %s %s · default %s · device runs %s · %s", lo, hi,
                      Unit(s).c_str(), def, a, s.live ? "live" : "only when stopped");
  ImGui::PopTextWrapPos();
}

}  // namespace

void DrawParametersPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out) {
  const auto& pv = m.params;
  if (detail::BeginPanel(kParametersWindow, detail::g_layout.parameters)) {
    const int changes = pv.DraftChanges();
    // Header: draft state, apply / discard.
    ImGui::AlignTextToFramePadding();
    if (changes == 0) {
      if (pv.applied_version == 0)
        ImGui::TextUnformatted("Device runs the defaults. No draft changes.");
      else
        ImGui::Text("Device runs v%d. No draft changes.", pv.applied_version);
    } else {
      ImGui::PushFont(Font(FontRole::kBold));
      char b[48];
      std::snprintf(b, sizeof b, changes == 1 ? "%d draft change" : "%d draft changes", changes);
      ColoredText(color::kWarn, b);
      ImGui::PopFont();
      ImGui::SameLine();
      ImGui::Text("vs v%d on the device", pv.applied_version);
    }
    const bool pending = pv.apply.state == ApplyStatus::State::kPending;
    ImGui::SameLine(ImGui::GetWindowContentRegionMax().x - 232.0f);
    if (ColorButton("Apply  Ctrl+Enter", color::kBlue, 150.0f, 0, changes > 0 && !pending))
      out.Push(intent::ApplyDraft{std::string(vs.note.data())});
    ImGui::SameLine();
    if (changes == 0) ImGui::BeginDisabled();
    if (Button("Discard", 76.0f)) {
      out.Push(intent::DiscardDraft{});
      for (auto& f : vs.fields) f.error.clear();
    }
    if (changes == 0) ImGui::EndDisabled();
    // Feedback note, saved with the version the apply makes.
    ImGui::SetNextItemWidth(-1);
    ImGui::InputTextWithHint("##note",
                             "Participant feedback, e.g. \"pulls too hard on the stairs\"",
                             vs.note.data(), vs.note.size());
    if (WidgetRegistry* r = GetWidgetRegistry()) r->Record("Feedback note##note");
    // The last apply's answer.
    switch (pv.apply.state) {
      case ApplyStatus::State::kNone:
        ImGui::TextDisabled("Apply sends the whole draft; the device takes all of it or none.");
        break;
      case ApplyStatus::State::kPending:
        ColoredText(color::kWarn, "Sending to the device...");
        break;
      case ApplyStatus::State::kAccepted:
        ColoredText(color::kOk, "\xE2\x9C\x93 " + pv.apply.message);
        break;
      case ApplyStatus::State::kRejected:
        ColoredText(color::kFault, "\xE2\x9C\x97 Refused: " + pv.apply.message);
        break;
      case ApplyStatus::State::kLost:
        ColoredText(color::kFault, "\xE2\x9C\x97 " + pv.apply.message);
        break;
    }

    // The table, grouped by layer.
    const float strip_h = ImGui::GetTextLineHeightWithSpacing() * 3.2f;
    ImGui::BeginChild("##paramtable", ImVec2(0, -strip_h), true);
    for (std::size_t g = 0; g < controller::kParamGroupNames.size(); ++g) {
      const auto group = static_cast<ParamGroup>(g);
      int group_changes = 0;
      for (std::size_t i = 0; i < kParamCount; ++i)
        if (kParamTable[i].group == group && pv.draft.values[i] != pv.applied.values[i])
          ++group_changes;
      char header[80];
      const std::string_view gname = controller::kParamGroupNames[g];
      if (group_changes > 0)
        std::snprintf(header, sizeof header, "%.*s  (%d changed)###group%zu",
                      static_cast<int>(gname.size()), gname.data(), group_changes, g);
      else
        std::snprintf(header, sizeof header, "%.*s###group%zu", static_cast<int>(gname.size()),
                      gname.data(), g);
      const bool default_open = group <= ParamGroup::kBlend || group == ParamGroup::kOutput;
      const bool open = ImGui::CollapsingHeader(
          header, default_open ? ImGuiTreeNodeFlags_DefaultOpen : ImGuiTreeNodeFlags_None);
      if (WidgetRegistry* r = GetWidgetRegistry()) r->Record(std::string(gname).c_str());
      if (!open) continue;
      char tid[32];
      std::snprintf(tid, sizeof tid, "##t%zu", g);
      if (!ImGui::BeginTable(tid, 5, ImGuiTableFlags_SizingFixedFit)) continue;
      ImGui::TableSetupColumn("Parameter", ImGuiTableColumnFlags_WidthStretch);
      ImGui::TableSetupColumn("Lock", ImGuiTableColumnFlags_WidthFixed, 30.0f);
      ImGui::TableSetupColumn("Range", ImGuiTableColumnFlags_WidthFixed, 100.0f);
      ImGui::TableSetupColumn("Value", ImGuiTableColumnFlags_WidthFixed, 58.0f);
      ImGui::TableSetupColumn("Unit", ImGuiTableColumnFlags_WidthFixed, 68.0f);
      for (std::size_t i = 0; i < kParamCount; ++i) {
        const auto& s = kParamTable[i];
        if (s.group != group) continue;
        const auto id = static_cast<ParamId>(i);
        if (s.side == ParamSide::kLeft && vs.pair_locked[i] &&
            pv.draft.values[i] == pv.draft.values[i + 1]) {
          Row(m, vs, out, id, true, nullptr);
          ++i;  // the right twin is this row too
        } else if (s.side == ParamSide::kLeft) {
          vs.pair_locked[i] = false;
          Row(m, vs, out, id, false, " (left)");
        } else if (s.side == ParamSide::kRight) {
          Row(m, vs, out, id, false, " (right)");
        } else {
          Row(m, vs, out, id, false, nullptr);
        }
      }
      ImGui::EndTable();
    }
    ImGui::EndChild();
    DetailStrip(m, vs);
  }
  ImGui::End();
}

}  // namespace exotune::ui
