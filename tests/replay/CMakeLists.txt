# Replay (issue 8). The replay code lives in app/design/replay_*.cpp (compiled into
# exotune-design); the unit tests compile those sources directly, the CLI tests run the
# real executable.
set(_replay_src ${CMAKE_SOURCE_DIR}/app/design)
exotune_add_test(NAME exotune_test_replay
  SOURCES test_replay_input.cpp test_replay_run.cpp test_replay_compare.cpp
          test_replay_number.cpp test_replay_params.cpp
          ${_replay_src}/replay_input.cpp ${_replay_src}/replay_run.cpp
          ${_replay_src}/replay_compare.cpp ${_replay_src}/replay_number.cpp
          ${_replay_src}/replay_params.cpp
  LIBS exotune::controller exotune::params_io
  LABELS unit)
target_include_directories(exotune_test_replay PRIVATE ${_replay_src})

exotune_add_test(NAME exotune_test_replay_cli
  SOURCES test_replay_cli.cpp
  LIBS exotune::controller exotune::params_io
  LABELS integration)
target_include_directories(exotune_test_replay_cli PRIVATE ${_replay_src})
add_dependencies(exotune_test_replay_cli exotune-design)
