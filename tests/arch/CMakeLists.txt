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

# The libraries above the law keep to their own dependencies too. Each rule lists what
# the library may link and include; anything else (DDS, the UI, devices, another part)
# fails its test. storage: the parameter table and its file format, SQLite, plus
# nlohmann-json (event payloads, profile export) and zlib (telemetry chunks).
function(exotune_dep_rule name target dirs allowed_libs allowed_includes)
  if(NOT TARGET ${target})
    return()
  endif()
  get_target_property(_l ${target} LINK_LIBRARIES)
  string(REPLACE ";" "," _l "${_l}")
  set(_args -DNAME=${target} -DLIBS=${_l} -DDIRS=${dirs} -DALLOWED_LIBS=${allowed_libs}
            -DALLOWED_INCLUDES=${allowed_includes})
  add_test(NAME arch.${name}_layering
    COMMAND ${CMAKE_COMMAND} ${_args} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_deps.cmake)
  set_tests_properties(arch.${name}_layering PROPERTIES LABELS unit)
  # The same rule with one planted include of another part must fail.
  add_test(NAME arch.${name}_layering_catches_violation
    COMMAND ${CMAKE_COMMAND} ${_args} -DEXTRA=${CMAKE_CURRENT_SOURCE_DIR}/bad_dep.hpp.txt
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_deps.cmake)
  set_tests_properties(arch.${name}_layering_catches_violation PROPERTIES LABELS unit
    WILL_FAIL TRUE)
endfunction()
set(_posix "^(unistd|fcntl|errno|time)\\.h$,^sys/(stat|types)\\.h$")
exotune_dep_rule(params_io exotune_params_io
  "${CMAKE_SOURCE_DIR}/controller/io"
  "exotune_controller,nlohmann_json::nlohmann_json"
  "^exotune/(controller|io)/,^nlohmann/json\\.hpp$,${_posix}")
exotune_dep_rule(design exotune_design
  "${CMAKE_SOURCE_DIR}/controller/design"
  "exotune_controller,NLopt::nlopt"
  "^exotune/(controller|design)/,^nlopt\\.hpp$")
exotune_dep_rule(storage exotune_storage
  "${CMAKE_SOURCE_DIR}/storage/include,${CMAKE_SOURCE_DIR}/storage/src"
  "exotune_controller,exotune::params_io,nlohmann_json::nlohmann_json,SQLite::SQLite3,ZLIB::ZLIB"
  "^exotune/(controller|io|storage)/,^nlohmann/json\\.hpp$,^sqlite3\\.h$,^zlib\\.h$,${_posix}")

# ./exotune bench's collector: a flat JSON of numbers; a non-number or duplicate fails.
add_test(NAME arch.bench_run_collects_figures
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_run_check.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(arch.bench_run_collects_figures PROPERTIES LABELS unit)
