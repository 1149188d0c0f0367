# exotune-controller: the on-device daemon and the lab bench tools, one executable.
# main.cpp dispatches: `exotune-controller TOOL ...` runs a tool (one file per tool
# family, globbed), anything else is the daemon's command line.
file(GLOB EXOTUNE_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(exotune-controller ${EXOTUNE_CONTROLLER_SOURCES})
target_link_libraries(exotune-controller PRIVATE
  exotune::device_codec CLI11::CLI11 nlohmann_json::nlohmann_json)
foreach(lib exotune_device exotune_device_sim)
  if(TARGET ${lib})
    target_link_libraries(exotune-controller PRIVATE ${lib})
  endif()
endforeach()
target_compile_options(exotune-controller PRIVATE ${EXOTUNE_WARNINGS})
target_compile_definitions(exotune-controller PRIVATE EXOTUNE_VERSION="${EXOTUNE_VERSION_STRING}")
