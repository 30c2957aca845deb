# SPDX-License-Identifier: BSD-3-Clause
# parakin::driver_socketcan — the A/D module on a Linux raw CAN / CAN FD socket
# (docs/can-frame-layout.md): the pure frame codec, the raw socket both CAN backends read
# through (can_socket.hpp) and the device::Source over it.
add_library(parakin_driver_socketcan src/can_codec.cpp src/can_socket.cpp src/socketcan.cpp)
add_library(parakin::driver_socketcan ALIAS parakin_driver_socketcan)
target_include_directories(parakin_driver_socketcan PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(parakin_driver_socketcan PUBLIC parakin::core PRIVATE parakin_warnings)
set_target_properties(parakin_driver_socketcan PROPERTIES POSITION_INDEPENDENT_CODE ON)
