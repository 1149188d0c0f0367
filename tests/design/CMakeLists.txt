# Phase-1 fit (issue 3): the optimiser library, the command line's bad-input handling,
# and the reproduction of the shipped default profile.
exotune_add_test(NAME exotune_test_design
  SOURCES test_sha256.cpp test_fit.cpp
  LIBS exotune::design exotune::params_io
  LABELS unit)
# These run the exotune-design binary (exit codes, messages, no partial output files).
exotune_add_test(NAME exotune_test_design_cli
  SOURCES test_fit_cli.cpp
  LIBS exotune::params_io
  LABELS integration)
add_dependencies(exotune_test_design_cli exotune-design)
exotune_add_test(NAME exotune_test_design_reproduce
  SOURCES test_fit_reproduces_default.cpp
  LIBS exotune::design exotune::params_io
  LABELS regression)
add_dependencies(exotune_test_design_reproduce exotune-design)
target_compile_definitions(exotune_test_design_cli PRIVATE
  EXOTUNE_VERSION_FOR_TEST="${EXOTUNE_VERSION_STRING}")
