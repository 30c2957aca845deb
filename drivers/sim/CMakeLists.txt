# SPDX-License-Identifier: BSD-3-Clause
# parakin::driver_sim — the simulated hand controller as a device::Source (header-only on
# parakin::core: sim/device.hpp).
add_library(parakin_driver_sim INTERFACE)
add_library(parakin::driver_sim ALIAS parakin_driver_sim)
target_include_directories(parakin_driver_sim INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(parakin_driver_sim INTERFACE parakin::core)
