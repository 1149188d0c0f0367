# Link tests (issue 5). Unit tests of the pure parts, and integration tests with separate
# processes: the device is the daemon itself, `exotune-controller --sim` (the simulated
# exoskeleton behind the real runtime, CAN frames and MIP packets; --events tells the
# test when it is ready and when it loses or regains its console, --estop-log when the
# e-stop's zero-torque frame went onto its CAN bus), and the console is a LinkClient in
# the test or exotune_link_test_client (a console driven over stdin), on loopback and
# across two network namespaces joined by a veth pair the test makes. Every test uses its
# own DDS domain id (STACK.md: ctest -j).
if(NOT TARGET exotune_link)
  return()
endif()

add_executable(exotune_link_test_client link_test_client.cpp)
target_link_libraries(exotune_link_test_client PRIVATE exotune::link)
target_compile_options(exotune_link_test_client PRIVATE ${EXOTUNE_WARNINGS})

# The development PKI the secured tests use, made once per build tree by the fixture.
set(EXOTUNE_LINK_PKI ${CMAKE_BINARY_DIR}/link-pki)
add_test(NAME link.make_dev_pki
  COMMAND bash ${CMAKE_SOURCE_DIR}/app/link/make-dev-pki.sh ${EXOTUNE_LINK_PKI})
set_tests_properties(link.make_dev_pki PROPERTIES FIXTURES_SETUP link_pki LABELS integration)

set(_link_defs EXOTUNE_LINK_PKI="${EXOTUNE_LINK_PKI}"
  EXOTUNE_LINK_DAEMON="$<TARGET_FILE:exotune-controller>"
  EXOTUNE_LINK_CLIENT="$<TARGET_FILE:exotune_link_test_client>")

exotune_add_test(NAME exotune_test_link_unit
  SOURCES spsc_queue_test.cpp validation_test.cpp convert_test.cpp loop_inbox_test.cpp
  LIBS exotune::link exotune_link_msgs
  LABELS unit)
target_include_directories(exotune_test_link_unit PRIVATE ${CMAKE_SOURCE_DIR}/app/link/src)

# The process tests need the daemon with its link (the device layer and exotune_link).
if(NOT TARGET exotune-controller OR NOT TARGET exotune_runtime)
  return()
endif()

# Discovery, commands, bad input and floods, late joiners, loss of either side, the e-stop's
# zero-torque frame (--estop-log) and the level ceiling (--loa-max); DDS Security.
add_executable(exotune_test_link_process process_test.cpp security_test.cpp)
target_link_libraries(exotune_test_link_process PRIVATE exotune::link GTest::gtest GTest::gtest_main
  nlohmann_json::nlohmann_json)
target_compile_options(exotune_test_link_process PRIVATE ${EXOTUNE_WARNINGS})
target_compile_definitions(exotune_test_link_process PRIVATE ${_link_defs})
add_dependencies(exotune_test_link_process exotune-controller exotune_link_test_client)
gtest_discover_tests(exotune_test_link_process TEST_PREFIX "link."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS integration FIXTURES_REQUIRED link_pki TIMEOUT 120
  ENVIRONMENT "${EXOTUNE_DDS_LOOPBACK_ENV}")

# Network namespaces: each case its own ctest test; exit code 77 (no netns: not root, no
# ip(8), no veth) is reported as SKIPPED, never as passed.
add_executable(exotune_test_link_netns netns_test.cpp)
target_link_libraries(exotune_test_link_netns PRIVATE exotune::link GTest::gtest)
target_compile_options(exotune_test_link_netns PRIVATE ${EXOTUNE_WARNINGS})
target_compile_definitions(exotune_test_link_netns PRIVATE ${_link_defs})
add_dependencies(exotune_test_link_netns exotune-controller exotune_link_test_client)
foreach(case CutLinkDeviceHoldsConsoleResyncs Kill9DeviceAcrossVethNoticedWithin1s)
  add_test(NAME link.netns.${case}
    COMMAND exotune_test_link_netns --gtest_filter=Netns.${case})
  set_tests_properties(link.netns.${case} PROPERTIES SKIP_RETURN_CODE 77 LABELS integration
    FIXTURES_REQUIRED link_pki TIMEOUT 120 RUN_SERIAL TRUE)
endforeach()
