# exotune_controller: the control law and the in-silico evaluator, pure (std + Eigen).
add_library(exotune_controller STATIC
  src/filters.cpp
  src/controller.cpp
  src/evaluator.cpp
)
add_library(exotune::controller ALIAS exotune_controller)
target_include_directories(exotune_controller PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(exotune_controller PUBLIC Eigen3::Eigen)
target_compile_options(exotune_controller PRIVATE ${EXOTUNE_STRICT_WARNINGS})

# exotune_params_io: parameter files (JSON) and normative data (CSV). Does I/O, so it is
# apart from the pure law; used by the design tool, the daemon, storage and the console.
add_library(exotune_params_io STATIC
  io/src/param_file.cpp
  io/src/normative_csv.cpp
)
add_library(exotune::params_io ALIAS exotune_params_io)
target_include_directories(exotune_params_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/io/include>)
target_link_libraries(exotune_params_io PUBLIC exotune_controller nlohmann_json::nlohmann_json)
target_compile_options(exotune_params_io PRIVATE ${EXOTUNE_WARNINGS})

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/design/CMakeLists.txt)
  add_subdirectory(design)
endif()
