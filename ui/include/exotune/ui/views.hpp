// The console's views: one function per panel, each drawing a read-only ConsoleModel
// and appending UiIntents (STYLE.md R12). ViewState holds presentation only (what is
// being typed, zoom and pan, which pair is locked): nothing a device or a record needs.
//
// Layout: DrawConsole places every panel in a fixed layout for the display size
// (device bar on top; participant, assistance and log on the left; live traces and
// the stride view in the middle; parameters and the preview on the right), so the
// same script presses the same pixels on every run.
//
// Keyboard (also listed in the device bar's help): Esc = STOP (always, even while
// typing); F5 = start assistance; F6 = stop assistance (ramp down); Ctrl+Up / Ctrl+Down
// = LoA target +/- 1 %; Ctrl+Enter = apply the draft; Ctrl+Backspace = discard it;
// F9 = pause/resume the traces; Tab / arrows / Space = ImGui keyboard navigation.
#pragma once

#include <array>
#include <exotune/ui/intents.hpp>
#include <exotune/ui/model.hpp>
#include <string>
#include <vector>

struct ImVec2;

namespace exotune::ui {

// Per-parameter text entry: what is typed, and why it was refused.
struct ParamField {
  std::array<char, 32> text{};
  bool editing = false;
  std::string error;  // non-empty: the last typed value was refused, with the bound
};

struct ViewState {
  float font_scale = 1.0f;
  // Live traces.
  bool traces_paused = false;
  double traces_paused_at_s = 0.0;  // right edge of the window while paused
  double traces_pan_s = 0.0;        // scrolled back while paused (>= 0)
  double traces_window_s = 20.0;    // 10..60 s
  bool show_velocity = false;
  bool show_context = true;
  // Assistance entry.
  double loa_target_edit = 0.0;  // [0, 1]; synced from the model when not being edited
  bool loa_target_touched = false;
  double ramp_rate_edit = 0.02;  // [1/s]
  double auto_target_Nm = 22.0;
  // Parameters.
  std::array<bool, controller::kParamCount> pair_locked{};  // indexed by the left id
  std::array<ParamField, controller::kParamCount> fields{};
  int focused_param = -1;  // shown in the detail strip
  std::array<char, 512> note{};
  // Participant form.
  std::array<char, 32> new_code{};
  double new_mass_kg = 70.0;
  double new_height_m = 1.70;
  std::array<char, 256> session_note{};
  // Preview.
  int preview_activity = 0;
  // Session log.
  bool log_follow = true;

  ViewState();
};

// Panels. Each draws inside an ImGui window it begins itself at pos/size.
void DrawDeviceBar(const ConsoleModel& m, ViewState& vs, UiIntents& out);
void DrawParticipantPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out);
void DrawAssistancePanel(const ConsoleModel& m, ViewState& vs, UiIntents& out);
void DrawParametersPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out);
void DrawPreviewPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out);
void DrawTracesPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out);
// The live traces' plots, top to bottom, as DrawTracesPanel stacks them: id, title (with
// units) and legend labels. "Simulated hip moment" is there only while the telemetry
// carries the simulator's truth (m.device.sim_truth).
struct TracePlotInfo {
  std::string id, title;
  std::vector<std::string> labels;
};
std::vector<TracePlotInfo> TracePlots(const ConsoleModel& m, const ViewState& vs);
void DrawStridePanel(const ConsoleModel& m, ViewState& vs, UiIntents& out);
void DrawLogPanel(const ConsoleModel& m, ViewState& vs, UiIntents& out);

// Global shortcuts (see the header comment). Called by DrawConsole.
void HandleShortcuts(const ConsoleModel& m, ViewState& vs, UiIntents& out);

// Every panel in the fixed layout, plus the shortcuts. Call between NewFrame and Render.
void DrawConsole(const ConsoleModel& m, ViewState& vs, UiIntents& out);

// Window titles (scripts and screenshots name panels by these).
inline constexpr const char* kDeviceWindow = "Device";
inline constexpr const char* kParticipantWindow = "Participant";
inline constexpr const char* kAssistanceWindow = "Assistance";
inline constexpr const char* kParametersWindow = "Parameters";
inline constexpr const char* kPreviewWindow = "Preview";
inline constexpr const char* kTracesWindow = "Live traces";
inline constexpr const char* kStrideWindow = "Stride view";
inline constexpr const char* kLogWindow = "Session log";

// A parameter's name in words (its doc up to the colon, without ", left"/", right").
std::string ParamTitle(controller::ParamId id);
// Parse what was typed into a parameter field (display units) and validate it against
// the table. On success *si is the SI value and the result is empty; otherwise the
// result says why, with the bound in display units ("above maximum 5.00 N·m/kg/rad").
std::string ParseParamEntry(controller::ParamId id, const char* text, double* si);

}  // namespace exotune::ui
