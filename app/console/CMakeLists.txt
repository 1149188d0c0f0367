# exotune: the console executable. The composition root of the UI: views (exotune_ui),
# a device source (local simulation now; the DDS link client later) and a record store
# (the SQLite storage library, or in memory), plus the render backends.
# exotune_console_core has no DDS; it links the storage library (StorageRecordStore's
# header holds a storage::Store, hence PUBLIC).
add_library(exotune_console_core STATIC
  console_app.cpp
  local_sim_source.cpp
  record_store.cpp
  storage_record_store.cpp
)
target_include_directories(exotune_console_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exotune_console_core PUBLIC exotune::ui exotune::controller
  exotune::storage)
target_compile_options(exotune_console_core PRIVATE ${EXOTUNE_WARNINGS})
target_compile_definitions(exotune_console_core PRIVATE
  EXOTUNE_VERSION="${EXOTUNE_VERSION_STRING}")

# The device source over the network (DDS). Its own target: the console core, and the
# views under it, do not depend on DDS.
if(TARGET exotune_link)
  add_library(exotune_console_link STATIC link_device_source.cpp)
  target_include_directories(exotune_console_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(exotune_console_link PUBLIC exotune_console_core exotune::link)
  target_compile_options(exotune_console_link PRIVATE ${EXOTUNE_WARNINGS})
endif()

if(TARGET exotune_ui_offscreen AND TARGET exotune_ui_desktop)
  add_executable(exotune main.cpp)
  target_link_libraries(exotune PRIVATE exotune_console_core exotune::params_io
    exotune_ui_offscreen exotune_ui_desktop CLI11::CLI11)
  if(TARGET exotune_console_link)
    target_link_libraries(exotune PRIVATE exotune_console_link)
    target_compile_definitions(exotune PRIVATE EXOTUNE_HAVE_LINK=1)
  endif()
  target_compile_options(exotune PRIVATE ${EXOTUNE_WARNINGS})
  target_compile_definitions(exotune PRIVATE EXOTUNE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
