# UI tests: views headless (no GL), the console's composition root, and screenshot
# tests of the console offscreen against golden RGB PNGs in assets/golden.
exotune_add_test(NAME exotune_test_ui
  SOURCES test_model.cpp test_views.cpp
  LIBS exotune::ui
  LABELS unit)

if(TARGET exotune_console_core)
  exotune_add_test(NAME exotune_test_console
    SOURCES test_console.cpp
    LIBS exotune_console_core exotune::params_io
    LABELS sim)
  # The console's records in a real SQLite file (StorageRecordStore), read back with the
  # storage library.
  find_package(SQLite3 REQUIRED)
  exotune_add_test(NAME exotune_test_console_storage
    SOURCES test_console_storage.cpp
    LIBS exotune_console_core exotune::params_io SQLite::SQLite3
    LABELS integration)
endif()

# Screenshot tests: one ctest per script in scripts/; each screenshot the script takes
# is compared with assets/golden/NAME.png. Tolerance (stated, small): a pixel differs
# when a channel is off by more than 16 levels; at most 0.1 % of pixels may differ.
# The renderer is deterministic (STACK.md), so a correct build matches exactly; the
# slack absorbs llvmpipe differences between machines. On failure the actual image and
# a diff (differing pixels red) are written next to the test's output.
# Regenerate after a deliberate change: tests/ui/regen_goldens.sh BUILD/bin
if(TARGET exotune AND TARGET exotune_ui_image)
  add_executable(exotune_ui_compare compare_main.cpp)
  target_link_libraries(exotune_ui_compare PRIVATE exotune_ui_image)
  target_compile_options(exotune_ui_compare PRIVATE ${EXOTUNE_WARNINGS})
  file(GLOB _scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*.txt)
  foreach(script ${_scripts})
    get_filename_component(name ${script} NAME_WE)
    add_test(NAME ui.screenshot.${name}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/screenshot_test.sh $<TARGET_FILE:exotune>
              $<TARGET_FILE:exotune_ui_compare> ${script} ${CMAKE_SOURCE_DIR}/assets/golden
              ${CMAKE_CURRENT_BINARY_DIR}/screenshots/${name})
    set_tests_properties(ui.screenshot.${name} PROPERTIES LABELS "golden;screenshot" TIMEOUT 300)
  endforeach()
  # Fallbacks: no fonts, no display, and the desktop path on Xvfb (SKIPPED without it).
  add_test(NAME ui.fallbacks
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fallbacks_test.sh $<TARGET_FILE:exotune>)
  set_tests_properties(ui.fallbacks PROPERTIES LABELS "integration" TIMEOUT 120
    SKIP_RETURN_CODE 77)
endif()
