# libFuzzer targets for the device decoders. A separate project, configured with clang
# by run_fuzz.sh (ctest test device.fuzz), because the main build may use GCC.
cmake_minimum_required(VERSION 3.25)
project(exotune_device_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(EXOTUNE_DEVICE_DIR "" CACHE PATH "device/ folder of the exotune tree")
set(codec ${EXOTUNE_DEVICE_DIR}/src/ak80_codec.cpp ${EXOTUNE_DEVICE_DIR}/src/mip_codec.cpp
          ${EXOTUNE_DEVICE_DIR}/src/can_text.cpp)
foreach(t can mip)
  add_executable(${t}_fuzz ${t}_fuzz.cpp ${codec})
  target_include_directories(${t}_fuzz PRIVATE ${EXOTUNE_DEVICE_DIR}/include)
  target_compile_options(${t}_fuzz PRIVATE -g -O1 -Wall -Wextra -Werror
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${t}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
