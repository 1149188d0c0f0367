# exotune_storage: participants, versioned profiles, sessions, events and telemetry
# recordings in one SQLite file (DESIGN.md section 7). Depends on the parameter table
# (exotune::controller, header-only use), the parameter file format (exotune::params_io)
# and SQLite; nothing of UI, DDS or devices.
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)

add_library(exotune_storage STATIC
  src/sqlite.cpp
  src/schema.cpp
  src/store.cpp
  src/profiles.cpp
  src/events.cpp
  src/telemetry.cpp
  src/session_writer.cpp
  src/export.cpp
  src/paths.cpp
)
add_library(exotune::storage ALIAS exotune_storage)
target_include_directories(exotune_storage PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(exotune_storage
  PUBLIC exotune_controller
  PRIVATE exotune::params_io nlohmann_json::nlohmann_json SQLite::SQLite3 ZLIB::ZLIB)
target_compile_options(exotune_storage PRIVATE ${EXOTUNE_WARNINGS} -Wshadow -Wconversion)

# The storage figures for ./exotune bench (tests/bench/storage_bench.sh runs it).
set(_storage_bench ${CMAKE_CURRENT_SOURCE_DIR}/../tests/bench/storage_bench.cpp)
if(EXISTS ${_storage_bench})
  add_executable(exotune-storage-bench ${_storage_bench})
  target_link_libraries(exotune-storage-bench PRIVATE exotune::storage SQLite::SQLite3)
  target_compile_options(exotune-storage-bench PRIVATE ${EXOTUNE_WARNINGS})
endif()
