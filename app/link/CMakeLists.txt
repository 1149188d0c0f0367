# exotune_link (exotune::link): the DDS link between the console and the device
# (DESIGN.md section 6, issue 5). Cyclone DDS 0.10 C API from Debian, wrapped in RAII.
#   exotune_link_msgs  the IDL contract compiled by idlc (generated C, its own flags)
#   exotune_link       LinkServer (device), LinkClient (console), validation, queues
if(NOT EXOTUNE_BUILD_DDS)
  return()
endif()
find_package(CycloneDDS REQUIRED)

# idlc_generate makes an INTERFACE target whose sources would be compiled into every
# consumer with that consumer's warnings; compile them once, here, in C, leniently.
idlc_generate(TARGET exotune_link_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/msgs/exotune_link.idl)
add_library(exotune_link_msgs STATIC)
target_link_libraries(exotune_link_msgs PRIVATE exotune_link_idl)
target_link_libraries(exotune_link_msgs PUBLIC CycloneDDS::ddsc)
target_include_directories(exotune_link_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(exotune_link_msgs exotune_link_idl_generate)
target_compile_options(exotune_link_msgs PRIVATE -w)

add_library(exotune_link STATIC
  src/types.cpp
  src/validation.cpp
  src/dds_util.cpp
  src/convert.cpp
  src/loop_inbox.cpp
  src/server.cpp
  src/client.cpp
)
add_library(exotune::link ALIAS exotune_link)
target_include_directories(exotune_link PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# The controller's table and Controller (ApplyToController) appear in public headers.
target_link_libraries(exotune_link PUBLIC exotune::controller Threads::Threads
  PRIVATE exotune_link_msgs CycloneDDS::ddsc)
target_compile_options(exotune_link PRIVATE ${EXOTUNE_WARNINGS} -Wshadow)
