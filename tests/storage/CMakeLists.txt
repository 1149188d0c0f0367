# Storage tests. Unit: codec, events, profiles, opening/migration, failures, export.
# Integration: real processes (kill -9 crash loop, two writers) and the exotune-db CLI.
find_package(SQLite3 REQUIRED)

exotune_add_test(NAME exotune_test_storage
  SOURCES test_telemetry.cpp test_events.cpp test_profiles.cpp test_open.cpp
          test_failures.cpp test_export.cpp
  LIBS exotune::storage exotune::params_io nlohmann_json::nlohmann_json SQLite::SQLite3
  LABELS unit)

# The writer process the crash and two-process tests start and kill.
add_executable(storage_writer_proc storage_writer_proc.cpp)
target_link_libraries(storage_writer_proc PRIVATE exotune::storage)
target_compile_options(storage_writer_proc PRIVATE ${EXOTUNE_WARNINGS})

exotune_add_test(NAME exotune_test_storage_processes
  SOURCES test_processes.cpp
  LIBS exotune::storage SQLite::SQLite3 Threads::Threads
  LABELS integration)
add_dependencies(exotune_test_storage_processes storage_writer_proc)
target_compile_definitions(exotune_test_storage_processes PRIVATE
  STORAGE_WRITER_PROC="$<TARGET_FILE:storage_writer_proc>")

if(TARGET exotune-db)
  exotune_add_test(NAME exotune_test_storage_cli
    SOURCES test_cli.cpp
    LIBS exotune::storage nlohmann_json::nlohmann_json SQLite::SQLite3
    LABELS integration)
  add_dependencies(exotune_test_storage_cli exotune-db)
  target_compile_definitions(exotune_test_storage_cli PRIVATE
    EXOTUNE_DB_EXE="$<TARGET_FILE:exotune-db>")
endif()

# The bench script prints the four storage figures in "name value" form.
if(TARGET exotune-storage-bench)
  add_test(NAME storage_bench_prints_its_figures
    COMMAND bash -c "out=$(${CMAKE_CURRENT_SOURCE_DIR}/../bench/storage_bench.sh $<TARGET_FILE_DIR:exotune-storage-bench> --saves 10 --minutes 0.2 --dir ${CMAKE_CURRENT_BINARY_DIR}/bench-smoke) || exit 1; echo \"$out\"; for f in profile_save_p50_us profile_save_p99_us recording_rate_x_realtime recording_MB_per_hour; do echo \"$out\" | grep -Eq \"^storage\\.$f [0-9]+(\\.[0-9]+)?$\" || { echo missing $f; exit 1; }; done")
  set_tests_properties(storage_bench_prints_its_figures PROPERTIES LABELS integration)
endif()
