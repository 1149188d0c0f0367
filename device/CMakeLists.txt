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
