// Scripted UI: press widgets by label, type, set sliders, wait, take screenshots.
//
// Dear ImGui 1.86 from Debian is built without the test-engine hooks, so the views
// report their scriptable widgets themselves: every widget made through ui/widgets.hpp
// records its label, window and rectangle in the current WidgetRegistry (when one is
// installed; otherwise recording is a no-op). The ScriptRunner then drives ImGui
// through its ordinary input (mouse position and buttons, keys, characters), so a
// scripted press goes through exactly the code a clinician's click does.
//
// Script language, one command a line, `#` starts a comment, labels in double quotes:
//   press "LABEL"                 click a button, checkbox, tab, selectable
//   type "LABEL" "TEXT"           click a text field, select all, type TEXT, Enter
//   set "LABEL" VALUE             Ctrl+click a slider or drag, type VALUE, Enter
//   key KEY                       e.g. Escape, F5, Ctrl+Enter, Ctrl+Up, Tab, Space
//   wait N                        N frames
//   wait_until QUERY OP VALUE [timeout N]   OP: < <= == != >= >; fails after N frames
//   expect QUERY OP VALUE         fails the script if false
//   screenshot NAME ["WINDOW"]    the whole frame, or cropped to a window
//   echo TEXT                     print a line
// LABEL is the widget's label as drawn, or its full label with a "##id" suffix, or
// "Window > label" to pick one of several. Queries are supplied by the application
// (ScriptHost::Query), e.g. loa_pct, peak_ext_Nm, state, draft_changes.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct ImGuiIO;

namespace exotune::ui {

// [SECTION] Widget registry

struct WidgetRecord {
  std::string window;  // name of the top-level window the widget is in
  std::string inner;   // name of the (child) window that scrolls it
  std::string label;   // full label as passed to ImGui
  unsigned int id = 0;
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // rectangle, screen pixels
  bool clipped = false;                  // not inside its window's visible area
};

class WidgetRegistry {
 public:
  void BeginFrame() { records_.clear(); }
  void Record(const char* label);  // call right after submitting the widget
  // Find by "label", "label##id" or "Window > label". Sets *error when none or several.
  const WidgetRecord* Find(std::string_view query, std::string* error) const;
  const std::vector<WidgetRecord>& records() const { return records_; }

 private:
  std::vector<WidgetRecord> records_;
};

// The registry widgets record into (nullptr: recording off). Not thread-safe.
void SetWidgetRegistry(WidgetRegistry* registry);
WidgetRegistry* GetWidgetRegistry();

// Key codes used in io.KeysDown. They equal GLFW's key codes, so the desktop backend
// and the offscreen runner fill the same slots and the views test the same keys.
namespace key {
inline constexpr int kSpace = 32, kA = 65, kC = 67, kV = 86, kX = 88, kY = 89, kZ = 90;
inline constexpr int kEscape = 256, kEnter = 257, kTab = 258, kBackspace = 259, kInsert = 260,
                     kDelete = 261, kRight = 262, kLeft = 263, kDown = 264, kUp = 265,
                     kPageUp = 266, kPageDown = 267, kHome = 268, kEnd = 269;
inline constexpr int kF1 = 290;  // F1..F12 are kF1 + 0..11
inline constexpr int kKeypadEnter = 335;
}  // namespace key
// Map ImGui's navigation keys (io.KeyMap) to the codes above.
void SetKeyMap(ImGuiIO& io);

// [SECTION] Script runner

struct ScriptHost {
  // A named value of the application's model for wait_until/expect, or nullopt.
  std::function<std::optional<double>(std::string_view)> query;
  // Save the frame just rendered (optionally cropped to a window) as NAME.png.
  // Returns an empty string or the error.
  std::function<std::string(const std::string& name, const std::string& window)> screenshot;
  std::function<void(const std::string&)> echo;
};

class ScriptRunner {
 public:
  // Parse a script; false with *error naming the line on a syntax error.
  bool Load(std::string_view text, std::string* error);
  bool LoadFile(const std::string& path, std::string* error);

  // Call before ImGui::NewFrame: feeds this frame's input into io.
  void BeforeFrame(ImGuiIO& io, const WidgetRegistry& registry, const ScriptHost& host);
  // Call after the frame is rendered (screenshots are taken here).
  void AfterFrame(const ScriptHost& host);

  bool done() const { return done_; }
  // This frame will be captured: it must be rasterised. Frames in between need only
  // ImGui's layout (a headless run may skip drawing them; the pixels of a captured
  // frame depend on its own draw data alone).
  bool wants_render() const { return screenshot_due_; }
  bool failed() const { return !error_.empty(); }
  const std::string& error() const { return error_; }
  int frames() const { return frame_; }

 private:
  struct Command {
    enum class Op { kPress, kType, kSet, kKey, kWait, kWaitUntil, kExpect, kScreenshot, kEcho };
    Op op = Op::kWait;
    std::string a, b;  // label / text / query / name, window
    std::string cmp;
    double value = 0.0;
    int frames = 0;
    int line = 0;
  };
  void Fail(const Command& c, const std::string& what);
  bool Compare(const Command& c, const ScriptHost& host, std::string* why) const;

  std::vector<Command> commands_;
  std::size_t pc_ = 0;
  int step_ = 0;    // sub-step within the current command
  int waited_ = 0;  // frames spent in the current command
  float target_x_ = 0, target_y_ = 0;
  bool screenshot_due_ = false;
  bool done_ = false;
  int frame_ = 0;
  std::string error_;
};

}  // namespace exotune::ui
