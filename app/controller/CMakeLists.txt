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

# The runtime behind the DDS link's CommandSink, and the telemetry/status bridge.
# app/link is added after this folder, so the target is defined once everything is
# configured (deferred to the end of the top-level directory).
set(EXOTUNE_CONTROLLER_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "app/controller")
function(exotune_add_runtime_link)
  if(TARGET exotune_runtime AND TARGET exotune_link)
    add_library(exotune_runtime_link STATIC ${EXOTUNE_CONTROLLER_DIR}/link/runtime_link.cpp)
    target_include_directories(exotune_runtime_link PUBLIC
      $<BUILD_INTERFACE:${EXOTUNE_CONTROLLER_DIR}>)
    target_link_libraries(exotune_runtime_link PUBLIC exotune_runtime exotune::link)
    target_compile_options(exotune_runtime_link PRIVATE ${EXOTUNE_WARNINGS})
    target_link_libraries(exotune-controller PRIVATE exotune_runtime_link)
    target_compile_definitions(exotune-controller PRIVATE EXOTUNE_HAVE_LINK=1)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL exotune_add_runtime_link)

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
