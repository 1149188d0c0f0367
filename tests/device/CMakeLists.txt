# Tests of device/ (codecs, transports, tools). Labels: unit, golden, integration.
exotune_add_test(NAME exotune_test_device_codec
  SOURCES ak80_codec_test.cpp can_text_test.cpp mip_codec_test.cpp
  LIBS exotune::device_codec
  LABELS "unit;golden")

# The bench tools, run as the real executable.
if(TARGET exotune-controller)
  exotune_add_test(NAME exotune_test_controller_tools
    SOURCES controller_tools_test.cpp
    LIBS nlohmann_json::nlohmann_json
    LABELS "integration")
  target_compile_definitions(exotune_test_controller_tools PRIVATE
    EXOTUNE_CONTROLLER_EXE="$<TARGET_FILE:exotune-controller>")
  add_dependencies(exotune_test_controller_tools exotune-controller)
endif()

# The serial transport over a real pseudo-terminal pair.
exotune_add_test(NAME exotune_test_device_serial
  SOURCES serial_pty_test.cpp
  LIBS exotune::device exotune::device_sim util Threads::Threads
  LABELS "integration")

# SocketCAN, on a real kernel CAN stack: the binary runs inside a Debian kernel under
# qemu (qemu_can_test.sh). Not a discovered gtest: it cannot run on this host's kernel.
add_executable(exotune_test_device_socketcan socketcan_test.cpp)
target_link_libraries(exotune_test_device_socketcan PRIVATE
  exotune::device GTest::gtest GTest::gtest_main Threads::Threads)
target_compile_options(exotune_test_device_socketcan PRIVATE ${EXOTUNE_WARNINGS})
add_test(NAME device.socketcan_in_qemu
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/qemu_can_test.sh $<TARGET_FILE:exotune_test_device_socketcan>)
# Serial: the emulation keeps a host core busy, and the timing tests beside it would pay.
set_tests_properties(device.socketcan_in_qemu PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 200 RUN_SERIAL TRUE LABELS "integration"
  ENVIRONMENT "EXOTUNE_SOURCE_DIR=${CMAKE_SOURCE_DIR}")

# The daemon in hardware mode end to end, in the same guest: `exotune-controller --can
# vcan0 --imu-* /dev/pts/N` against `exotune-controller sim-rig` (hardware_mode_test.sh).
# Two vCPUs for the two processes; serial, since an emulated guest shares the host's
# cores with nothing else only then (its loop must keep time for the fault checks).
if(TARGET exotune-controller AND TARGET exotune_runtime)
add_test(NAME device.hardware_mode_in_qemu
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/qemu_can_test.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/hardware_mode_test.sh $<TARGET_FILE_DIR:exotune-controller>
          ${CMAKE_SOURCE_DIR})
set_tests_properties(device.hardware_mode_in_qemu PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE LABELS "integration"
  ENVIRONMENT "EXOTUNE_SOURCE_DIR=${CMAKE_SOURCE_DIR};EXOTUNE_QEMU_SMP=2;EXOTUNE_QEMU_TIMEOUT=360")
endif()

# libFuzzer: built with clang in a separate project and run for a bounded time.
add_test(NAME device.fuzz_decoders
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${CMAKE_SOURCE_DIR}
          ${CMAKE_BINARY_DIR}/device-fuzz)
# Serial: its clang build (-j 2) and the fuzzers take both cores; the timing tests of the
# daemon and the link must not run beside it.
set_tests_properties(device.fuzz_decoders PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE LABELS "fuzz")

# Simulated AK80-9 over the in-process virtual CAN bus.
exotune_add_test(NAME exotune_test_device_sim
  SOURCES sim_ak80_test.cpp
  LIBS exotune::device_sim
  LABELS "sim")

# The daemon's runtime in process against the simulated exoskeleton (lock-step ticks):
# lifecycle, commands and every fault reaction checked on the CAN frames sent.
if(TARGET exotune_runtime)
  exotune_add_test(NAME exotune_test_device_runtime
    SOURCES runtime_test.cpp scenario_test.cpp drivers_test.cpp sim_rig_test.cpp
    LIBS exotune_runtime
    LABELS "sim")
endif()

# The daemon as a process: flags, statistics, SIGTERM, scenario errors, and a recorded
# log replayed bit for bit by exotune-design (issue 8).
if(TARGET exotune-controller AND TARGET exotune_runtime AND TARGET exotune-design)
  exotune_add_test(NAME exotune_test_device_daemon
    SOURCES daemon_test.cpp
    LIBS nlohmann_json::nlohmann_json
    LABELS "integration;sim")
  target_compile_definitions(exotune_test_device_daemon PRIVATE
    EXOTUNE_CONTROLLER_EXE="$<TARGET_FILE:exotune-controller>"
    EXOTUNE_DESIGN_EXE="$<TARGET_FILE:exotune-design>")
  add_dependencies(exotune_test_device_daemon exotune-controller exotune-design)
endif()
