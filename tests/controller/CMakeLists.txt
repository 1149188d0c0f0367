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
