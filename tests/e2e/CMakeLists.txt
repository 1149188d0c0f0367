# The end-to-end session (issue 7): exotune-controller --sim and the console as separate
# processes over the secured DDS link, a real SQLite file; then the records and the
# device's command log are checked (e2e_check.cpp).
if(NOT TARGET exotune OR NOT TARGET exotune-controller OR NOT TARGET exotune_console_link
   OR NOT TARGET exotune_storage)
  return()
endif()
add_executable(exotune_e2e_check e2e_check.cpp)
target_link_libraries(exotune_e2e_check PRIVATE exotune::storage exotune::controller
  nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_options(exotune_e2e_check PRIVATE ${EXOTUNE_WARNINGS})
add_test(NAME e2e.session
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e_session.sh $<TARGET_FILE_DIR:exotune>
          ${CMAKE_BINARY_DIR}/link-pki ${CMAKE_CURRENT_BINARY_DIR}/session 170)
set_tests_properties(e2e.session PROPERTIES LABELS "integration;e2e" TIMEOUT 300
  FIXTURES_REQUIRED link_pki RUN_SERIAL TRUE ENVIRONMENT "${EXOTUNE_DDS_LOOPBACK_ENV}")

# ConsoleApp over the real link against the daemon, exotune-controller --sim (a separate
# process).
add_executable(exotune_test_console_link console_link_test.cpp)
target_link_libraries(exotune_test_console_link PRIVATE exotune_console_link GTest::gtest
  GTest::gtest_main)
target_include_directories(exotune_test_console_link PRIVATE ${CMAKE_SOURCE_DIR}/tests/link)
target_compile_options(exotune_test_console_link PRIVATE ${EXOTUNE_WARNINGS})
target_compile_definitions(exotune_test_console_link PRIVATE
  EXOTUNE_LINK_PKI="${CMAKE_BINARY_DIR}/link-pki"
  EXOTUNE_LINK_DAEMON="$<TARGET_FILE:exotune-controller>"
  EXOTUNE_LINK_CLIENT="$<TARGET_FILE:exotune_link_test_client>")
add_dependencies(exotune_test_console_link exotune-controller)
# One label: PROPERTIES is a flat list, so "integration;e2e" would split there and every
# property after it (the PKI fixture, the timeout, DDS pinned to lo) was silently lost.
gtest_discover_tests(exotune_test_console_link TEST_PREFIX "e2e."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS e2e FIXTURES_REQUIRED link_pki TIMEOUT 120
  ENVIRONMENT "${EXOTUNE_DDS_LOOPBACK_ENV}")

# ./exotune demo's job in a scratch data directory: offscreen to the end, and Ctrl-C on
# Xvfb (SKIPPED without xvfb-run, which .ci/debian-packages.txt installs).
add_test(NAME e2e.demo
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/demo_test.sh ${CMAKE_SOURCE_DIR} $<TARGET_FILE_DIR:exotune>)
set_tests_properties(e2e.demo PROPERTIES LABELS "integration;e2e" TIMEOUT 300 RUN_SERIAL TRUE
  SKIP_RETURN_CODE 77 ENVIRONMENT "${EXOTUNE_DDS_LOOPBACK_ENV}")
