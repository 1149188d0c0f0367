# The README's parameter table is generated from the table, never typed twice.
add_test(NAME arch.readme_param_table_current
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_sections.sh ${CMAKE_BINARY_DIR}/bin
          ${CMAKE_SOURCE_DIR}/README.md)
set_tests_properties(arch.readme_param_table_current PROPERTIES LABELS unit)

# Layering (DESIGN.md section 2, STYLE.md "Allowed dependency directions"): each rule
# lists what a library may link and include; anything else (DDS, the UI, devices,
# another part) fails its test. storage: the parameter table and its file format, SQLite, plus
# nlohmann-json (event payloads, profile export) and zlib (telemetry chunks).
function(exotune_dep_rule name target dirs allowed_libs allowed_includes)
  cmake_parse_arguments(R "" "STD;CATCHES" "" ${ARGN})
  if(NOT TARGET ${target})
    return()
  endif()
  get_target_property(_l ${target} LINK_LIBRARIES)
  string(REPLACE ";" "," _l "${_l}")
  set(_args -DNAME=${target} -DLIBS=${_l} -DDIRS=${dirs} -DALLOWED_LIBS=${allowed_libs}
            -DALLOWED_INCLUDES=${allowed_includes} -DSTD=${R_STD})
  add_test(NAME arch.${name}_layering
    COMMAND ${CMAKE_COMMAND} ${_args} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_deps.cmake)
  set_tests_properties(arch.${name}_layering PROPERTIES LABELS unit)
  # The same rule with a planted file (an include of the link, and <iostream>) must name
  # the planted include(s) it forbids: CATCHES, a regex of the message.
  add_test(NAME arch.${name}_layering_catches_violation
    COMMAND ${CMAKE_COMMAND} ${_args} -DEXTRA=${CMAKE_CURRENT_SOURCE_DIR}/bad_dep.hpp.txt
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_deps.cmake)
  set_tests_properties(arch.${name}_layering_catches_violation PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "${R_CATCHES}")
endfunction()
set(_posix "^(unistd|fcntl|errno|time)\\.h$,^sys/(stat|types)\\.h$")
set(_link_caught "bad_dep.hpp.txt: #include exotune/link/client.hpp")
# controller/ (the pure law): only these standard headers, Eigen and itself; links only
# Eigen (DESIGN.md section 2). <iostream> is I/O: the planted one must be caught too.
exotune_dep_rule(controller exotune_controller
  "${CMAKE_SOURCE_DIR}/controller/include,${CMAKE_SOURCE_DIR}/controller/src"
  "Eigen3::Eigen"
  "^exotune/controller/,^Eigen/"
  STD "algorithm,array,bit,cassert,cmath,cstddef,cstdint,cstring,limits,numeric,optional,span,string,string_view,type_traits,utility,vector,functional,tuple,initializer_list"
  CATCHES "#include iostream.*#include exotune/link/client.hpp|#include exotune/link/client.hpp.*#include iostream")
exotune_dep_rule(params_io exotune_params_io
  "${CMAKE_SOURCE_DIR}/controller/io"
  "exotune_controller,nlohmann_json::nlohmann_json"
  "^exotune/(controller|io)/,^nlohmann/json\\.hpp$,${_posix}" CATCHES "${_link_caught}")
exotune_dep_rule(design exotune_design
  "${CMAKE_SOURCE_DIR}/controller/design"
  "exotune_controller,NLopt::nlopt"
  "^exotune/(controller|design)/,^nlopt\\.hpp$" CATCHES "${_link_caught}")
exotune_dep_rule(storage exotune_storage
  "${CMAKE_SOURCE_DIR}/storage/include,${CMAKE_SOURCE_DIR}/storage/src"
  "exotune_controller,exotune::params_io,nlohmann_json::nlohmann_json,SQLite::SQLite3,ZLIB::ZLIB"
  "^exotune/(controller|io|storage)/,^nlohmann/json\\.hpp$,^sqlite3\\.h$,^zlib\\.h$,${_posix}"
  CATCHES "${_link_caught}")

# ./exotune bench's collector: a flat JSON of numbers; a non-number or duplicate fails.
add_test(NAME arch.bench_run_collects_figures
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench_run_check.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(arch.bench_run_collects_figures PROPERTIES LABELS unit)
