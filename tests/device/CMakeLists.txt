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
