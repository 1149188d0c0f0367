# exotune-db: the study coordinator's command line (./exotune db ARGS).
add_executable(exotune-db main.cpp)
target_link_libraries(exotune-db PRIVATE exotune::storage CLI11::CLI11)
target_compile_options(exotune-db PRIVATE ${EXOTUNE_WARNINGS})
