// Render backends, linked only by executables (STYLE.md R12): the views never see them.
// Both use Dear ImGui's OpenGL3 renderer on a 3.3 core context, compiled from the source
// Debian ships with our own loader (gl_loader.hpp), so the offscreen and the desktop
// paths draw the same pixels.
#pragma once

#include <memory>
#include <string>

#include "image.hpp"

struct ImDrawData;

namespace exotune::ui {

class RenderBackend {
 public:
  virtual ~RenderBackend() = default;
  // Platform input and display size for the next frame; false when the user closed
  // the window. Call before ImGui::NewFrame.
  virtual bool BeginFrame() = 0;
  // Draw the frame (and present it, on a desktop). Call after ImGui::Render.
  virtual void EndFrame(ImDrawData* data) = 0;
  // The frame just drawn as RGB, cropped to x, y, w, h (top-down; 0 size: whole).
  virtual RgbImage Capture(int x, int y, int w, int h) = 0;
  // After the font atlas changed (ui::LoadFonts).
  virtual void RebuildFontTexture() = 0;
  virtual std::string Describe() const = 0;
  // The colour the frame is cleared to (the console's background).
  virtual void SetClearColor(float r, float g, float b) = 0;
  // Keep each frame readable by Capture (a desktop reads back only when asked).
  virtual void SetReadback(bool on) { (void)on; }  // e.g. "OSMesa llvmpipe, OpenGL 4.5"
};

// Offscreen (OSMesa). Returns nullptr with *error set when OSMesa or GL fails.
// The ImGui context must exist. Frame time is not read from a clock: the caller sets
// io.DeltaTime, so a scripted run is the same on every machine.
std::unique_ptr<RenderBackend> MakeOffscreenBackend(int width, int height, std::string* error);
// Desktop window (GLFW). Returns nullptr with *error set when there is no display.
std::unique_ptr<RenderBackend> MakeDesktopBackend(int width, int height, const std::string& title,
                                                  std::string* error);

}  // namespace exotune::ui
