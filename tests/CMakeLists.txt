# exotune_add_test(NAME n SOURCES ... LIBS ... LABELS unit|golden|sim|regression|integration)
# One executable per area, discovered by gtest so each TEST is its own ctest case.
function(exotune_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_options(${T_NAME} PRIVATE ${EXOTUNE_WARNINGS})
  target_compile_definitions(${T_NAME} PRIVATE
    EXOTUNE_SOURCE_DIR="${CMAKE_SOURCE_DIR}" EXOTUNE_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(${T_NAME} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

# DDS in tests stays on loopback: Cyclone would otherwise pick eth0 and multicast its
# discovery onto the machine's network. Tests that make their own network namespaces
# (tests/link netns) do not use this.
set(EXOTUNE_DDS_LOOPBACK_ENV
  "CYCLONEDDS_URI=<General><Interfaces><NetworkInterface name='lo'/></Interfaces></General>")

foreach(area arch controller design replay device storage ui app link e2e bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt AND NOT area IN_LIST EXOTUNE_SKIP_PARTS)
    add_subdirectory(${area})
  endif()
endforeach()
