# Benchmarks print figures; they are not timed tests. ./exotune bench runs them all
# (bench/run.sh) and collects `figure.name value` lines into a table and JSON.
add_executable(exotune_bench_controller controller_bench.cpp)
target_link_libraries(exotune_bench_controller PRIVATE exotune::controller benchmark::benchmark)
target_compile_options(exotune_bench_controller PRIVATE ${EXOTUNE_WARNINGS})
