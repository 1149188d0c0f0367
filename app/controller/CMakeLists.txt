# exotune-controller: the on-device daemon and the lab bench tools, one executable.
# main.cpp dispatches: `exotune-controller TOOL ...` runs a tool (one file per tool
# family, globbed), anything else is the daemon's command line.
#
# exotune_runtime: the daemon's parts as a library (device lifecycle orchestration, the
# loop, the simulated exoskeleton and its scenarios), so tests drive them in process.
if(TARGET exotune_device AND TARGET exotune_device_sim)
  file(GLOB EXOTUNE_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/runtime/*.cpp)
  add_library(exotune_runtime STATIC ${EXOTUNE_RUNTIME_SOURCES})
  target_include_directories(exotune_runtime PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/app/design>)  # replay_log.hpp (header-only)
  target_link_libraries(exotune_runtime PUBLIC
    exotune::controller exotune::params_io exotune_device exotune_device_sim Threads::Threads)
  target_compile_options(exotune_runtime PRIVATE ${EXOTUNE_STRICT_WARNINGS})
endif()

file(GLOB EXOTUNE_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(exotune-controller ${EXOTUNE_CONTROLLER_SOURCES})
target_link_libraries(exotune-controller PRIVATE
  exotune::device_codec CLI11::CLI11 nlohmann_json::nlohmann_json)
if(TARGET exotune_runtime)
  target_link_libraries(exotune-controller PRIVATE exotune_runtime)
  target_compile_definitions(exotune-controller PRIVATE EXOTUNE_HAVE_RUNTIME=1)
endif()
target_compile_options(exotune-controller PRIVATE ${EXOTUNE_WARNINGS})
target_compile_definitions(exotune-controller PRIVATE EXOTUNE_VERSION="${EXOTUNE_VERSION_STRING}"
  EXOTUNE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
