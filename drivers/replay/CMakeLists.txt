# SPDX-License-Identifier: BSD-3-Clause
# parakin::driver_replay — plays hcd recordings and counts-log CSVs as a device::Source;
# also the recording format and its writer thread (recording.hpp), and candump -l logs
# (candump.hpp; decoded by the CAN backends' decoders in hcd).
find_package(Threads REQUIRED)
add_library(parakin_driver_replay recording.cpp replay.cpp candump.cpp)
add_library(parakin::driver_replay ALIAS parakin_driver_replay)
target_include_directories(parakin_driver_replay PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(parakin_driver_replay PUBLIC parakin::core parakin::io Threads::Threads
  PRIVATE parakin_warnings)
set_target_properties(parakin_driver_replay PROPERTIES POSITION_INDEPENDENT_CODE ON)
