#include "gl_loader.hpp"  // before GLFW: GL comes from ImGui's loader, not GL/gl.h
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <vector>

#include "backend.hpp"

namespace exotune::ui {
namespace {

// The views test io.KeysDown with ui::key codes; GLFW's backend fills it with GLFW codes.
static_assert(GLFW_KEY_ESCAPE == 256 && GLFW_KEY_F1 == 290 && GLFW_KEY_ENTER == 257 &&
                  GLFW_KEY_UP == 265 && GLFW_KEY_KP_ENTER == 335,
              "ui::key codes must equal GLFW's");

class DesktopBackend final : public RenderBackend {
 public:
  ~DesktopBackend() override {
    if (imgui_gl_) ImGui_ImplOpenGL3_Shutdown();
    if (imgui_glfw_) ImGui_ImplGlfw_Shutdown();
    if (win_) glfwDestroyWindow(win_);
    if (glfw_) glfwTerminate();
  }
  bool Init(int w, int h, const std::string& title, std::string* error) {
    if (!glfwInit()) {
      *error = "no display: GLFW could not start (set DISPLAY, or run with --offscreen)";
      return false;
    }
    glfw_ = true;
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    win_ = glfwCreateWindow(w, h, title.c_str(), nullptr, nullptr);
    if (!win_) {
      *error = "GLFW could not open an OpenGL 3.3 core window";
      return false;
    }
    glfwMakeContextCurrent(win_);
    glfwSwapInterval(1);
    if (!LoadGl(reinterpret_cast<GL3WGetProcAddressProc>(&glfwGetProcAddress))) {
      *error = "OpenGL functions could not be loaded through GLFW";
      return false;
    }
    imgui_glfw_ = ImGui_ImplGlfw_InitForOpenGL(win_, true);
    imgui_gl_ = ImGui_ImplOpenGL3_Init("#version 330 core");
    if (!imgui_glfw_ || !imgui_gl_) {
      *error = "ImGui GLFW/OpenGL2 backend failed to initialise";
      return false;
    }
    const char* r = reinterpret_cast<const char*>(glGetString(kGlRenderer));
    describe_ = std::string("GLFW window, ") + (r ? r : "?");
    return true;
  }
  bool BeginFrame() override {
    glfwPollEvents();
    if (glfwWindowShouldClose(win_)) return false;
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    return true;
  }
  void EndFrame(ImDrawData* data) override {
    int w = 0, h = 0;
    glfwGetFramebufferSize(win_, &w, &h);
    glViewport(0, 0, w, h);
    glClearColor(clear_[0], clear_[1], clear_[2], 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(data);
    last_w_ = w;
    last_h_ = h;
    pixels_.resize(static_cast<std::size_t>(w) * h * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    if (capture_next_) glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels_.data());
    glfwSwapBuffers(win_);
  }
  RgbImage Capture(int x, int y, int w, int h) override {
    return FromGlRgba(pixels_.data(), last_w_, last_h_, x, y, w, h);
  }
  void RebuildFontTexture() override {
    ImGui_ImplOpenGL3_DestroyFontsTexture();
    ImGui_ImplOpenGL3_CreateFontsTexture();
  }
  std::string Describe() const override { return describe_; }
  void SetClearColor(float r, float g, float b) override {
    clear_[0] = r, clear_[1] = g, clear_[2] = b;
  }
  void SetReadback(bool on) override { capture_next_ = on; }

 private:
  GLFWwindow* win_ = nullptr;
  bool glfw_ = false, imgui_glfw_ = false, imgui_gl_ = false;
  bool capture_next_ = false;  // read back each frame only when screenshots are wanted
  int last_w_ = 0, last_h_ = 0;
  std::vector<unsigned char> pixels_;
  std::string describe_;
  float clear_[3] = {0.965f, 0.965f, 0.960f};
};

}  // namespace

std::unique_ptr<RenderBackend> MakeDesktopBackend(int width, int height, const std::string& title,
                                                  std::string* error) {
  auto b = std::make_unique<DesktopBackend>();
  if (!b->Init(width, height, title, error)) return nullptr;
  return b;
}

}  // namespace exotune::ui
