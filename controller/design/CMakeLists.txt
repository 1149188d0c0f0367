# exotune_design: the Phase-1 fit (issue 3, DESIGN.md section 4). The objective runs the
# real law (exotune_controller's evaluator) over normative data; NLopt (Debian
# libnlopt-cxx-dev) minimises it within the parameter table's bounds. Pure computation:
# reading files and writing results is the app's job (app/design/fit_*.cpp).
find_package(NLopt REQUIRED CONFIG)
add_library(exotune_design STATIC
  src/fit.cpp
  src/sha256.cpp
)
add_library(exotune::design ALIAS exotune_design)
target_include_directories(exotune_design PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(exotune_design PUBLIC exotune_controller PRIVATE NLopt::nlopt)
target_compile_options(exotune_design PRIVATE ${EXOTUNE_STRICT_WARNINGS})
