// The stripped gl3w implementation that ships with Dear ImGui, compiled once here.
#define IMGL3W_IMPL
#include "gl_loader.hpp"

namespace exotune::ui {
namespace {
void (*g_finish)() = nullptr;
}

bool LoadGl(GL3WGetProcAddressProc get_proc) {
  g_finish = reinterpret_cast<void (*)()>(get_proc("glFinish"));
  return imgl3wInit2(get_proc) == GL3W_OK;
}

void GlFinish() {
  if (g_finish) g_finish();
}

}  // namespace exotune::ui
