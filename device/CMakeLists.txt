# device/: the hardware as the controller's computer sees it (DESIGN.md section 5).
#   exotune_device_codec  pure codecs over byte spans (AK80-9 MIT CAN, MIP), no I/O
#   exotune_device        Linux transports (SocketCAN, termios serial) and drivers
#   exotune_device_sim    simulated AK80-9s and IMUs behind the same interfaces

add_library(exotune_device_codec STATIC
  src/ak80_codec.cpp
  src/mip_codec.cpp
  src/can_text.cpp
)
add_library(exotune::device_codec ALIAS exotune_device_codec)
target_include_directories(exotune_device_codec PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_options(exotune_device_codec PRIVATE ${EXOTUNE_STRICT_WARNINGS})

# Linux transports and drivers.
add_library(exotune_device STATIC
  src/status.cpp
  src/posix_serial_port.cpp
  src/mip_stream.cpp
  src/socketcan_bus.cpp
  src/ak80_actuator.cpp
  src/imu_driver.cpp
)
add_library(exotune::device ALIAS exotune_device)
target_include_directories(exotune_device PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(exotune_device PUBLIC exotune_device_codec)
target_compile_options(exotune_device PRIVATE ${EXOTUNE_STRICT_WARNINGS})

# Simulated devices behind the same interfaces (a product feature: --sim).
add_library(exotune_device_sim STATIC
  sim/src/sim_imu.cpp
  sim/src/virtual_can_bus.cpp
  sim/src/sim_ak80.cpp
  sim/src/sim_imu_port.cpp
  sim/src/pty_wire.cpp
)
add_library(exotune::device_sim ALIAS exotune_device_sim)
target_include_directories(exotune_device_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/sim/include>)
target_link_libraries(exotune_device_sim PUBLIC exotune_device exotune_device_codec util)
target_compile_options(exotune_device_sim PRIVATE ${EXOTUNE_STRICT_WARNINGS})
