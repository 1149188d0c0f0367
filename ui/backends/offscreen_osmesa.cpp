// The loader first: it provides the GL types and keeps GL/gl.h (via osmesa.h) out.
#include "gl_loader.hpp"
// osmesa.h takes these from GL/gl.h.
#ifndef GLAPI
#define GLAPI extern
#endif
#ifndef GLAPIENTRY
#define GLAPIENTRY
#endif
// clang-format off
#include <GL/osmesa.h>
// clang-format on
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <vector>

#include "backend.hpp"

namespace exotune::ui {
namespace {

GL3WglProc OsMesaProc(const char* name) {
  return reinterpret_cast<GL3WglProc>(OSMesaGetProcAddress(name));
}

class OffscreenBackend final : public RenderBackend {
 public:
  OffscreenBackend(int w, int h) : w_(w), h_(h), buf_(static_cast<std::size_t>(w) * h * 4) {}
  ~OffscreenBackend() override {
    if (imgui_init_) ImGui_ImplOpenGL3_Shutdown();
    if (ctx_) OSMesaDestroyContext(ctx_);
  }
  bool Init(std::string* error) {
    // A 3.3 core profile context (llvmpipe gives 4.5 core).
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           3,
                           0};
    ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx_) {
      *error = "OSMesa could not create an OpenGL 3.3 core context (is libosmesa6 installed?)";
      return false;
    }
    if (!OSMesaMakeCurrent(ctx_, buf_.data(), GL_UNSIGNED_BYTE, w_, h_)) {
      *error = "OSMesaMakeCurrent failed";
      return false;
    }
    if (!LoadGl(&OsMesaProc)) {
      *error = "OpenGL functions could not be loaded from OSMesa";
      return false;
    }
    if (!ImGui_ImplOpenGL3_Init("#version 330 core")) {
      *error = "ImGui OpenGL3 backend failed to initialise on OSMesa";
      return false;
    }
    imgui_init_ = true;
    const char* r = reinterpret_cast<const char*>(glGetString(kGlRenderer));
    const char* v = reinterpret_cast<const char*>(glGetString(kGlVersion));
    describe_ = std::string("OSMesa ") + (r ? r : "?") + ", OpenGL " + (v ? v : "?");
    return true;
  }
  bool BeginFrame() override {
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(static_cast<float>(w_), static_cast<float>(h_));
    io.DisplayFramebufferScale = ImVec2(1, 1);
    ImGui_ImplOpenGL3_NewFrame();
    return true;
  }
  void EndFrame(ImDrawData* data) override {
    glViewport(0, 0, w_, h_);
    glClearColor(clear_[0], clear_[1], clear_[2], 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(data);
    GlFinish();
  }
  RgbImage Capture(int x, int y, int w, int h) override {
    // OSMesa renders into buf_, bottom row first, as glReadPixels would return it.
    return FromGlRgba(buf_.data(), w_, h_, x, y, w, h);
  }
  void RebuildFontTexture() override {
    ImGui_ImplOpenGL3_DestroyFontsTexture();
    ImGui_ImplOpenGL3_CreateFontsTexture();
  }
  std::string Describe() const override { return describe_; }
  void SetClearColor(float r, float g, float b) override {
    clear_[0] = r, clear_[1] = g, clear_[2] = b;
  }

 private:
  int w_, h_;
  std::vector<unsigned char> buf_;
  OSMesaContext ctx_ = nullptr;
  bool imgui_init_ = false;
  std::string describe_;
  float clear_[3] = {0.965f, 0.965f, 0.960f};
};

}  // namespace

std::unique_ptr<RenderBackend> MakeOffscreenBackend(int width, int height, std::string* error) {
  if (width < 64 || height < 64 || width > 8192 || height > 8192) {
    *error = "offscreen size out of range (64..8192)";
    return nullptr;
  }
  auto b = std::make_unique<OffscreenBackend>(width, height);
  if (!b->Init(error)) return nullptr;
  return b;
}

}  // namespace exotune::ui
