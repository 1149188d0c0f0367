# exotune_ui: Dear ImGui views over one ConsoleModel, emitting UiIntents (DESIGN.md
# section 8, STYLE.md R12). No DDS, no SQLite, no devices, no GL: the render backends
# are separate targets below, linked only by executables.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

add_library(exotune_ui STATIC
  src/model.cpp
  src/plot.cpp
  src/theme.cpp
  src/widgets.cpp
  src/automation.cpp
  src/view_device.cpp
  src/view_participant.cpp
  src/view_assistance.cpp
  src/view_parameters.cpp
  src/view_preview.cpp
  src/view_traces.cpp
  src/view_stride.cpp
  src/view_log.cpp
  src/view_console.cpp
)
add_library(exotune::ui ALIAS exotune_ui)
target_include_directories(exotune_ui PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(exotune_ui PUBLIC exotune::controller PkgConfig::IMGUI)
target_compile_options(exotune_ui PRIVATE ${EXOTUNE_WARNINGS})

# RGB PNG files (stb_image_write / stb_image from libstb): screenshots and golden diffs.
add_library(exotune_ui_image STATIC backends/image.cpp)
add_library(exotune::ui_image ALIAS exotune_ui_image)
target_include_directories(exotune_ui_image PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/backends>)
target_link_libraries(exotune_ui_image PUBLIC PkgConfig::IMGUI)
target_compile_options(exotune_ui_image PRIVATE ${EXOTUNE_WARNINGS})

# The OpenGL3 renderer: the backend source Debian ships, compiled here over our loader
# (backends/gl_loader.hpp explains why the prebuilt one cannot serve OSMesa).
set(EXOTUNE_IMGUI_GL3_SOURCE /usr/share/doc/libimgui-dev/examples/backends/imgui_impl_opengl3.cpp
  CACHE FILEPATH "imgui_impl_opengl3.cpp shipped by libimgui-dev")
if(EXISTS ${EXOTUNE_IMGUI_GL3_SOURCE})
  add_library(exotune_ui_gl STATIC backends/gl_loader.cpp ${EXOTUNE_IMGUI_GL3_SOURCE})
  target_include_directories(exotune_ui_gl PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/backends>
    PRIVATE /usr/include/imgui/backends)
  target_compile_definitions(exotune_ui_gl PUBLIC IMGUI_IMPL_OPENGL_LOADER_CUSTOM)
  # The shipped backend includes no GL header under the custom loader: give it ours.
  set_source_files_properties(${EXOTUNE_IMGUI_GL3_SOURCE} PROPERTIES
    COMPILE_OPTIONS "-include;${CMAKE_CURRENT_SOURCE_DIR}/backends/gl_loader.hpp;-w")
  # Debian's imgui 1.86 gl3w declares `GL3WglProc ptr[53]` in a union whose struct side
  # has 54 members, and fills 54 entries through ptr[]: inside the union's storage (no
  # memory is overwritten), but UBSan's bounds check stops there. Not our code to fix.
  set_source_files_properties(backends/gl_loader.cpp PROPERTIES
    COMPILE_OPTIONS "-w;-fno-sanitize=bounds")
  target_link_libraries(exotune_ui_gl PUBLIC PkgConfig::IMGUI ${CMAKE_DL_LIBS})

  # Offscreen: an OSMesa 3.3 core context.
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
  if(OSMESA_FOUND)
    add_library(exotune_ui_offscreen STATIC backends/offscreen_osmesa.cpp)
    add_library(exotune::ui_offscreen ALIAS exotune_ui_offscreen)
    target_link_libraries(exotune_ui_offscreen PUBLIC exotune_ui_image exotune_ui_gl
      PRIVATE PkgConfig::OSMESA)
    target_compile_options(exotune_ui_offscreen PRIVATE ${EXOTUNE_WARNINGS})
  endif()

  # Desktop: a GLFW window (GLFW loads libGL itself at run time).
  find_package(glfw3 3.3 QUIET)
  if(glfw3_FOUND)
    add_library(exotune_ui_desktop STATIC backends/desktop_glfw.cpp)
    add_library(exotune::ui_desktop ALIAS exotune_ui_desktop)
    target_link_libraries(exotune_ui_desktop PUBLIC exotune_ui_image exotune_ui_gl PRIVATE glfw)
    target_compile_options(exotune_ui_desktop PRIVATE ${EXOTUNE_WARNINGS})
  endif()
else()
  message(WARNING "exotune ui: ${EXOTUNE_IMGUI_GL3_SOURCE} not found (libimgui-dev): "
                  "no render backend, the console executable is not built")
endif()
