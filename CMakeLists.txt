cmake_minimum_required(VERSION 3.25)
project(exotune VERSION 0.1.0 LANGUAGES C CXX)

option(EXOTUNE_WERROR "Treat warnings as errors" ON)
option(EXOTUNE_BUILD_DEVICE "Build the device layer (Linux)" ON)
option(EXOTUNE_BUILD_UI "Build the console UI" ON)
option(EXOTUNE_BUILD_DDS "Build the DDS link" ON)
set(EXOTUNE_SANITIZE "" CACHE STRING "Sanitizers, e.g. address;undefined")
set(EXOTUNE_SKIP_PARTS "" CACHE STRING "Parts not to build (developer convenience), e.g. storage;ui")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

if(EXOTUNE_SANITIZE)
  string(REPLACE ";" "," _san "${EXOTUNE_SANITIZE}")
  add_compile_options(-fsanitize=${_san} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_san})
endif()

# Warnings for every target of ours; stricter ones for the real-time parts (STYLE.md R15).
set(EXOTUNE_WARNINGS -Wall -Wextra -Wpedantic)
if(EXOTUNE_WERROR)
  list(APPEND EXOTUNE_WARNINGS -Werror)
endif()
set(EXOTUNE_STRICT_WARNINGS ${EXOTUNE_WARNINGS} -Wdouble-promotion -Wconversion -Wshadow)

# Version string baked into tools and provenance records.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE EXOTUNE_GIT_DESCRIBE
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT EXOTUNE_GIT_DESCRIBE)
  set(EXOTUNE_GIT_DESCRIBE "unknown")
endif()
set(EXOTUNE_VERSION_STRING "${PROJECT_VERSION}+${EXOTUNE_GIT_DESCRIBE}")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)

enable_testing()
include(GoogleTest)

add_subdirectory(controller)
foreach(part device storage ui app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt AND NOT part IN_LIST EXOTUNE_SKIP_PARTS)
    add_subdirectory(${part})
  endif()
endforeach()
add_subdirectory(tests)
