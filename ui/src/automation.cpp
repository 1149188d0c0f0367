#include <imgui.h>
#include <imgui_internal.h>

#include <cfloat>
#include <charconv>
#include <cmath>
#include <exotune/ui/automation.hpp>
#include <fstream>
#include <sstream>

namespace exotune::ui {
namespace {

WidgetRegistry* g_registry = nullptr;

std::string_view VisibleLabel(std::string_view label) {
  const auto p = label.find("##");
  return p == std::string_view::npos ? label : label.substr(0, p);
}

// Split a line into words; "quoted strings" are one word (with \" for a quote).
bool Tokenize(std::string_view line, std::vector<std::string>* out, std::string* error) {
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size() || line[i] == '#') break;
    std::string w;
    if (line[i] == '"') {
      ++i;
      bool closed = false;
      while (i < line.size()) {
        if (line[i] == '\\' && i + 1 < line.size()) {
          w += line[i + 1];
          i += 2;
        } else if (line[i] == '"') {
          ++i;
          closed = true;
          break;
        } else {
          w += line[i++];
        }
      }
      if (!closed) {
        *error = "unterminated quote";
        return false;
      }
    } else {
      while (i < line.size() && line[i] != ' ' && line[i] != '\t') w += line[i++];
    }
    out->push_back(std::move(w));
  }
  return true;
}

bool ParseNumber(const std::string& s, double* v) {
  const char* b = s.data();
  const char* e = b + s.size();
  auto r = std::from_chars(b, e, *v);
  return r.ec == std::errc() && r.ptr == e;
}

struct KeyChord {
  bool ctrl = false, shift = false, alt = false;
  int code = -1;
};

bool ParseKey(const std::string& s, KeyChord* k) {
  std::string rest = s;
  for (;;) {
    if (rest.rfind("Ctrl+", 0) == 0) {
      k->ctrl = true;
      rest = rest.substr(5);
    } else if (rest.rfind("Shift+", 0) == 0) {
      k->shift = true;
      rest = rest.substr(6);
    } else if (rest.rfind("Alt+", 0) == 0) {
      k->alt = true;
      rest = rest.substr(4);
    } else {
      break;
    }
  }
  static const std::pair<const char*, int> kNames[] = {{"Escape", key::kEscape},
                                                       {"Enter", key::kEnter},
                                                       {"Tab", key::kTab},
                                                       {"Backspace", key::kBackspace},
                                                       {"Delete", key::kDelete},
                                                       {"Right", key::kRight},
                                                       {"Left", key::kLeft},
                                                       {"Down", key::kDown},
                                                       {"Up", key::kUp},
                                                       {"PageUp", key::kPageUp},
                                                       {"PageDown", key::kPageDown},
                                                       {"Home", key::kHome},
                                                       {"End", key::kEnd},
                                                       {"Space", key::kSpace}};
  for (const auto& [n, c] : kNames) {
    if (rest == n) {
      k->code = c;
      return true;
    }
  }
  if (rest.size() >= 2 && rest[0] == 'F') {
    double f = 0;
    if (ParseNumber(rest.substr(1), &f) && f >= 1 && f <= 12) {
      k->code = key::kF1 + static_cast<int>(f) - 1;
      return true;
    }
  }
  if (rest.size() == 1 && rest[0] >= 'A' && rest[0] <= 'Z') {
    k->code = rest[0];
    return true;
  }
  return false;
}

constexpr int kFindPatienceFrames = 60;  // a widget may appear after a state change
constexpr int kDefaultTimeoutFrames = 600;

}  // namespace

// [SECTION] Registry

void SetWidgetRegistry(WidgetRegistry* registry) { g_registry = registry; }
WidgetRegistry* GetWidgetRegistry() { return g_registry; }

void WidgetRegistry::Record(const char* label) {
  ImGuiContext& g = *GImGui;
  ImGuiWindow* w = g.CurrentWindow;
  if (!w) return;
  WidgetRecord r;
  r.window = w->RootWindow ? w->RootWindow->Name : w->Name;
  // The window that scrolls this item: the nearest one (itself or a parent) that can.
  ImGuiWindow* s = w;
  while (s && s->ScrollMax.y <= 0.0f && s->ParentWindow) s = s->ParentWindow;
  r.inner = s ? s->Name : w->Name;
  r.label = label;
  r.id = g.LastItemData.ID;
  const ImRect bb = g.LastItemData.Rect;
  r.x0 = bb.Min.x;
  r.y0 = bb.Min.y;
  r.x1 = bb.Max.x;
  r.y1 = bb.Max.y;
  const ImRect clip = w->ClipRect;
  r.clipped = !(bb.Min.y >= clip.Min.y - 0.5f && bb.Max.y <= clip.Max.y + 0.5f &&
                bb.Min.x >= clip.Min.x - 0.5f && bb.Max.x <= clip.Max.x + 0.5f);
  records_.push_back(std::move(r));
}

const WidgetRecord* WidgetRegistry::Find(std::string_view query, std::string* error) const {
  std::string_view window, label = query;
  if (const auto p = query.find(" > "); p != std::string_view::npos) {
    window = query.substr(0, p);
    label = query.substr(p + 3);
  }
  const WidgetRecord* found = nullptr;
  int count = 0;
  std::string where;
  for (const auto& r : records_) {
    if (!window.empty() && r.window != window) continue;
    if (r.label != label && VisibleLabel(r.label) != label) continue;
    if (!found) found = &r;
    ++count;
    where += (where.empty() ? "" : ", ") + r.window;
  }
  if (count == 0) {
    *error = "no widget labelled \"" + std::string(query) + "\" on screen";
    return nullptr;
  }
  if (count > 1) {
    *error = std::to_string(count) + " widgets labelled \"" + std::string(query) + "\" (in " +
             where + "): write \"Window > label\" or the full label with ##id";
    return nullptr;
  }
  return found;
}

void SetKeyMap(ImGuiIO& io) {
  io.KeyMap[ImGuiKey_Tab] = key::kTab;
  io.KeyMap[ImGuiKey_LeftArrow] = key::kLeft;
  io.KeyMap[ImGuiKey_RightArrow] = key::kRight;
  io.KeyMap[ImGuiKey_UpArrow] = key::kUp;
  io.KeyMap[ImGuiKey_DownArrow] = key::kDown;
  io.KeyMap[ImGuiKey_PageUp] = key::kPageUp;
  io.KeyMap[ImGuiKey_PageDown] = key::kPageDown;
  io.KeyMap[ImGuiKey_Home] = key::kHome;
  io.KeyMap[ImGuiKey_End] = key::kEnd;
  io.KeyMap[ImGuiKey_Insert] = key::kInsert;
  io.KeyMap[ImGuiKey_Delete] = key::kDelete;
  io.KeyMap[ImGuiKey_Backspace] = key::kBackspace;
  io.KeyMap[ImGuiKey_Space] = key::kSpace;
  io.KeyMap[ImGuiKey_Enter] = key::kEnter;
  io.KeyMap[ImGuiKey_Escape] = key::kEscape;
  io.KeyMap[ImGuiKey_KeyPadEnter] = key::kKeypadEnter;
  io.KeyMap[ImGuiKey_A] = key::kA;
  io.KeyMap[ImGuiKey_C] = key::kC;
  io.KeyMap[ImGuiKey_V] = key::kV;
  io.KeyMap[ImGuiKey_X] = key::kX;
  io.KeyMap[ImGuiKey_Y] = key::kY;
  io.KeyMap[ImGuiKey_Z] = key::kZ;
}

// [SECTION] Script runner

bool ScriptRunner::Load(std::string_view text, std::string* error) {
  commands_.clear();
  pc_ = 0;
  step_ = waited_ = frame_ = 0;
  done_ = false;
  error_.clear();
  std::istringstream in{std::string(text)};
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::vector<std::string> w;
    std::string err;
    auto bad = [&](const std::string& why) {
      *error = "script line " + std::to_string(n) + ": " + why + ": " + line;
      return false;
    };
    if (!Tokenize(line, &w, &err)) return bad(err);
    if (w.empty()) continue;
    Command c;
    c.line = n;
    const std::string& op = w[0];
    if (op == "press" || op == "click") {
      if (w.size() != 2) return bad("usage: press \"LABEL\"");
      c.op = Command::Op::kPress;
      c.a = w[1];
    } else if (op == "type") {
      if (w.size() != 3) return bad("usage: type \"LABEL\" \"TEXT\"");
      c.op = Command::Op::kType;
      c.a = w[1];
      c.b = w[2];
    } else if (op == "set") {
      if (w.size() != 3) return bad("usage: set \"LABEL\" VALUE");
      c.op = Command::Op::kSet;
      c.a = w[1];
      c.b = w[2];
    } else if (op == "key") {
      KeyChord k;
      if (w.size() != 2 || !ParseKey(w[1], &k)) return bad("usage: key KEY (e.g. Escape, F5)");
      c.op = Command::Op::kKey;
      c.a = w[1];
    } else if (op == "wait") {
      double f = 0;
      if (w.size() != 2 || !ParseNumber(w[1], &f) || f < 0) return bad("usage: wait FRAMES");
      c.op = Command::Op::kWait;
      c.frames = static_cast<int>(f);
    } else if (op == "wait_until" || op == "expect") {
      const bool wait = op == "wait_until";
      if (!(w.size() == 4 || (wait && w.size() == 6 && w[4] == "timeout")))
        return bad("usage: " + op + " QUERY OP VALUE" + (wait ? " [timeout FRAMES]" : ""));
      c.op = wait ? Command::Op::kWaitUntil : Command::Op::kExpect;
      c.a = w[1];
      c.cmp = w[2];
      if (c.cmp != "<" && c.cmp != "<=" && c.cmp != "==" && c.cmp != "!=" && c.cmp != ">=" &&
          c.cmp != ">")
        return bad("unknown comparison '" + c.cmp + "'");
      if (!ParseNumber(w[3], &c.value)) return bad("not a number '" + w[3] + "'");
      c.frames = kDefaultTimeoutFrames;
      double t = 0;
      if (w.size() == 6) {
        if (!ParseNumber(w[5], &t)) return bad("not a number '" + w[5] + "'");
        c.frames = static_cast<int>(t);
      }
    } else if (op == "screenshot") {
      if (w.size() < 2 || w.size() > 3) return bad("usage: screenshot NAME [\"WINDOW\"]");
      c.op = Command::Op::kScreenshot;
      c.a = w[1];
      if (w.size() == 3) c.b = w[2];
    } else if (op == "echo") {
      c.op = Command::Op::kEcho;
      for (std::size_t i = 1; i < w.size(); ++i) c.a += (i > 1 ? " " : "") + w[i];
    } else {
      return bad("unknown command '" + op + "'");
    }
    commands_.push_back(std::move(c));
  }
  done_ = commands_.empty();
  return true;
}

bool ScriptRunner::LoadFile(const std::string& path, std::string* error) {
  std::ifstream f(path);
  if (!f) {
    *error = "cannot read script " + path;
    return false;
  }
  std::stringstream ss;
  ss << f.rdbuf();
  return Load(ss.str(), error);
}

void ScriptRunner::Fail(const Command& c, const std::string& what) {
  error_ = "script line " + std::to_string(c.line) + ": " + what;
  done_ = true;
}

bool ScriptRunner::Compare(const Command& c, const ScriptHost& host, std::string* why) const {
  const auto v = host.query ? host.query(c.a) : std::nullopt;
  if (!v) {
    *why = "unknown query '" + c.a + "'";
    return false;
  }
  const double x = *v, y = c.value;
  bool ok = false;
  if (c.cmp == "<") ok = x < y;
  if (c.cmp == "<=") ok = x <= y;
  if (c.cmp == "==") ok = x == y;
  if (c.cmp == "!=") ok = x != y;
  if (c.cmp == ">=") ok = x >= y;
  if (c.cmp == ">") ok = x > y;
  if (!ok) {
    std::ostringstream os;
    os << c.a << " is " << x << ", expected " << c.cmp << " " << y;
    *why = os.str();
  }
  return ok;
}

void ScriptRunner::BeforeFrame(ImGuiIO& io, const WidgetRegistry& registry,
                               const ScriptHost& host) {
  ++frame_;
  // Release everything held by the previous frame unless a step holds it again.
  io.MouseDown[0] = false;
  io.KeyCtrl = io.KeyShift = io.KeyAlt = false;
  for (bool& k : io.KeysDown) k = false;
  if (done_) return;

  auto next = [&] {
    ++pc_;
    step_ = waited_ = 0;
    if (pc_ >= commands_.size()) done_ = true;
  };
  auto mouse_away = [&] { io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX); };

  // Commands that need no frame of their own run back to back.
  for (int guard = 0; guard < 1000 && !done_; ++guard) {
    Command& c = commands_[pc_];
    switch (c.op) {
      case Command::Op::kEcho:
        if (host.echo) host.echo(c.a);
        next();
        continue;
      case Command::Op::kExpect: {
        std::string why;
        if (!Compare(c, host, &why)) return Fail(c, "expect failed: " + why);
        next();
        continue;
      }
      case Command::Op::kWaitUntil: {
        std::string why;
        if (Compare(c, host, &why)) {
          next();
          continue;
        }
        if (why.rfind("unknown query", 0) == 0) return Fail(c, why);
        if (++waited_ > c.frames)
          return Fail(c, "timed out after " + std::to_string(c.frames) + " frames: " + why);
        return;
      }
      case Command::Op::kWait:
        if (waited_++ >= c.frames) {
          next();
          continue;
        }
        return;
      case Command::Op::kScreenshot:
        // Rendered this frame, saved in AfterFrame.
        screenshot_due_ = true;
        mouse_away();
        return;
      case Command::Op::kKey: {
        KeyChord k;
        ParseKey(c.a, &k);
        if (step_ == 0) {
          io.KeyCtrl = k.ctrl;
          io.KeyShift = k.shift;
          io.KeyAlt = k.alt;
          io.KeysDown[k.code] = true;
          ++step_;
          return;
        }
        next();
        continue;
      }
      case Command::Op::kPress:
      case Command::Op::kType:
      case Command::Op::kSet: {
        if (step_ == 0) {
          // Find the widget (drawn in the previous frame) and aim at its centre.
          std::string err;
          const WidgetRecord* r = registry.Find(c.a, &err);
          if (!r) {
            if (++waited_ > kFindPatienceFrames) return Fail(c, err);
            mouse_away();
            return;
          }
          if (r->clipped) {
            if (++waited_ > kFindPatienceFrames)
              return Fail(c, "\"" + c.a + "\" stays outside its window's visible area");
            if (ImGuiWindow* w = ImGui::FindWindowByName(r->inner.c_str())) {
              const float local_y = r->y0 - w->Pos.y + w->Scroll.y;
              ImGui::SetScrollY(w, std::max(0.0f, local_y - w->Size.y * 0.4f));
            }
            mouse_away();
            return;
          }
          target_x_ = 0.5f * (r->x0 + r->x1);
          target_y_ = 0.5f * (r->y0 + r->y1);
          io.MousePos = ImVec2(target_x_, target_y_);
          step_ = 1;
          return;
        }
        if (step_ == 1 || step_ == 2) {
          // The layout may have moved since the widget was found (a list grew): aim
          // again, and start the click over if it moved.
          std::string err;
          const WidgetRecord* r = registry.Find(c.a, &err);
          const float x = r ? 0.5f * (r->x0 + r->x1) : -1.0f;
          const float y = r ? 0.5f * (r->y0 + r->y1) : -1.0f;
          if (!r || r->clipped || std::fabs(x - target_x_) > 0.5f ||
              std::fabs(y - target_y_) > 0.5f) {
            step_ = 0;
            mouse_away();
            return;
          }
        }
        io.MousePos = ImVec2(target_x_, target_y_);
        if (step_ == 1) {  // button down (Ctrl held for a slider: text entry)
          io.MouseDown[0] = true;
          io.KeyCtrl = c.op == Command::Op::kSet;
          step_ = 2;
          return;
        }
        if (step_ == 2) {  // button up: a press completes here
          step_ = c.op == Command::Op::kPress ? 9 : 3;
          return;
        }
        if (step_ == 3) {  // select all of the field
          io.KeyCtrl = true;
          io.KeysDown[key::kA] = true;
          step_ = 4;
          return;
        }
        if (step_ == 4) {
          io.AddInputCharactersUTF8(c.b.c_str());
          step_ = 5;
          return;
        }
        if (step_ == 5) {
          io.KeysDown[key::kEnter] = true;
          step_ = 9;
          return;
        }
        mouse_away();
        next();
        return;
      }
    }
  }
}

void ScriptRunner::AfterFrame(const ScriptHost& host) {
  if (!screenshot_due_ || done_) return;
  screenshot_due_ = false;
  Command& c = commands_[pc_];
  const std::string err = host.screenshot ? host.screenshot(c.a, c.b) : "no screenshot host";
  if (!err.empty()) return Fail(c, "screenshot " + c.a + ": " + err);
  ++pc_;
  step_ = waited_ = 0;
  if (pc_ >= commands_.size()) done_ = true;
}

}  // namespace exotune::ui
