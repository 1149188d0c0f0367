exotune_add_test(NAME exotune_test_controller
  SOURCES test_params.cpp test_filters.cpp test_law.cpp test_properties.cpp
  LIBS exotune::controller exotune::params_io
  LABELS unit)
# The allocation counter replaces global operator new: its own executable.
exotune_add_test(NAME exotune_test_controller_alloc
  SOURCES test_allocations.cpp
  LIBS exotune::controller
  LABELS unit)
exotune_add_test(NAME exotune_test_evaluator
  SOURCES test_evaluator.cpp test_normative_csv.cpp
  LIBS exotune::controller exotune::params_io
  LABELS golden)
add_test(NAME cli.design_evaluate
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/evaluate_cli.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.design_evaluate PROPERTIES LABELS integration)
