// A Dear ImGui context with no render backend (the role imgui_impl_null plays in
// imgui's examples): views run, lay out and emit intents; nothing is rasterised.
#pragma once

#include <imgui.h>

#include <exotune/ui/automation.hpp>
#include <exotune/ui/theme.hpp>
#include <exotune/ui/views.hpp>
#include <string>

namespace exotune::ui::test {

class Headless {
 public:
  Headless() {
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(1280, 800);
    io.IniFilename = nullptr;
    io.DeltaTime = 1.0f / 60.0f;
    io.ConfigFlags |= ImGuiConfigFlags_NavEnableKeyboard;
    SetKeyMap(io);
    LoadFonts(1.0f);
    ApplyStyle(1.0f);
    SetWidgetRegistry(&registry_);
  }
  ~Headless() {
    SetWidgetRegistry(nullptr);
    ImGui::DestroyContext();
  }
  // One frame of the whole console; with a runner, its input for this frame first.
  UiIntents Frame(const ConsoleModel& m, ViewState& vs, ScriptRunner* runner = nullptr) {
    ImGuiIO& io = ImGui::GetIO();
    if (runner) runner->BeforeFrame(io, registry_, host_);
    ImGui::NewFrame();
    registry_.BeginFrame();
    UiIntents out;
    DrawConsole(m, vs, out);
    ImGui::Render();
    if (runner) runner->AfterFrame(host_);
    return out;
  }
  // Run a script to its end (or `max_frames`), collecting every intent.
  UiIntents RunScript(const std::string& script, const ConsoleModel& m, ViewState& vs,
                      std::string* error, int max_frames = 600) {
    ScriptRunner r;
    UiIntents all;
    if (!r.Load(script, error)) return all;
    for (int f = 0; f < max_frames && !r.done(); ++f) {
      UiIntents i = Frame(m, vs, &r);
      for (auto& x : i.items) all.items.push_back(std::move(x));
    }
    if (r.failed()) *error = r.error();
    return all;
  }
  WidgetRegistry& registry() { return registry_; }
  ScriptHost& host() { return host_; }

 private:
  WidgetRegistry registry_;
  ScriptHost host_;
};

}  // namespace exotune::ui::test
