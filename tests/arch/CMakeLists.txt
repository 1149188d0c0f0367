# Layering: controller/ (the pure law) includes only the standard library, Eigen and
# itself, and links only Eigen (DESIGN.md section 2, STYLE.md "Allowed dependency
# directions"). The check fails the test if either rule is broken.
get_target_property(_libs exotune_controller LINK_LIBRARIES)
string(REPLACE ";" "," _libs "${_libs}")
add_test(NAME arch.controller_layering
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR} -DLIBS=${_libs}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(arch.controller_layering PROPERTIES LABELS unit)
# The checker itself must catch a forbidden include (a planted bad file).
add_test(NAME arch.layering_check_catches_violation
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR} -DLIBS=Eigen3::Eigen
          -DEXTRA=${CMAKE_CURRENT_SOURCE_DIR}/bad_include.hpp.txt
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.cmake)
set_tests_properties(arch.layering_check_catches_violation PROPERTIES LABELS unit WILL_FAIL TRUE)

# The README's parameter table is generated from the table, never typed twice.
add_test(NAME arch.readme_param_table_current
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_sections.sh ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_SOURCE_DIR}/README.md)
set_tests_properties(arch.readme_param_table_current PROPERTIES LABELS unit)
