# SPDX-License-Identifier: BSD-3-Clause
# parakin::driver_canopen — CiA 401 analog-input modules on a CANopen bus (docs/canopen.md):
# the pure CiA 301 / 401 codec and decoder, and the device::Source over drivers/socketcan's
# raw socket.
find_package(Threads REQUIRED)
add_library(parakin_driver_canopen src/canopen_codec.cpp src/canopen.cpp)
add_library(parakin::driver_canopen ALIAS parakin_driver_canopen)
target_include_directories(parakin_driver_canopen PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(parakin_driver_canopen PUBLIC parakin::core parakin::driver_socketcan Threads::Threads
  PRIVATE parakin_warnings)
set_target_properties(parakin_driver_canopen PROPERTIES POSITION_INDEPENDENT_CODE ON)
