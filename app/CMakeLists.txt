# The composition root: executables. Each tool's sources live in their own folder and
# are globbed, so a new subcommand is a new file.
file(GLOB EXOTUNE_DESIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/design/*.cpp)
add_executable(exotune-design ${EXOTUNE_DESIGN_SOURCES})
target_link_libraries(exotune-design PRIVATE exotune::controller exotune::params_io CLI11::CLI11)
if(TARGET exotune_design)
  target_link_libraries(exotune-design PRIVATE exotune_design)
endif()
target_compile_options(exotune-design PRIVATE ${EXOTUNE_WARNINGS})
target_compile_definitions(exotune-design PRIVATE
  EXOTUNE_VERSION="${EXOTUNE_VERSION_STRING}" EXOTUNE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# link first: the daemon and the console both link it.
foreach(sub link controller db console)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt AND NOT "app_${sub}" IN_LIST EXOTUNE_SKIP_PARTS)
    add_subdirectory(${sub})
  endif()
endforeach()
