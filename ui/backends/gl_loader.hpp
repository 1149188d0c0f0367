// OpenGL entry points for the render backends, loaded at run time from the context's
// own GetProcAddress (OSMesaGetProcAddress or glfwGetProcAddress).
//
// Why: the prebuilt OpenGL3 backend's loader resolves GLX stubs from glvnd's libGL,
// which do nothing on an OSMesa context (STACK.md). So the backend source Debian ships
// (libimgui-dev's examples/backends/imgui_impl_opengl3.cpp) is compiled in the build
// with IMGUI_IMPL_OPENGL_LOADER_CUSTOM over ImGui's own stripped gl3w table, filled
// here. No executable links libGL, so the offscreen and desktop paths cannot bind each
// other's GL symbols by accident.
#pragma once

#include <backends/imgui_impl_opengl3_loader.h>

namespace exotune::ui {
inline constexpr GLenum kGlRenderer = 0x1F01;  // GL_RENDERER (not in the stripped header)
inline constexpr GLenum kGlVersion = 0x1F02;   // GL_VERSION
// Fill the GL function table from `get_proc`; false if the context is older than 3.0.
bool LoadGl(GL3WGetProcAddressProc get_proc);
// glFinish is not in ImGui's stripped table; resolved by LoadGl too.
void GlFinish();
}  // namespace exotune::ui
