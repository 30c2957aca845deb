# SPDX-License-Identifier: BSD-3-Clause
# firmware_arm_size: cross-compile fdp_float.cpp for a Cortex-M4F with Debian's
# arm-none-eabi-g++ and report the image size. Skipped (not failed) without the toolchain.
find_program(PARAKIN_BASH bash REQUIRED)
get_target_property(_eigen_inc Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
list(GET _eigen_inc 0 _eigen_inc)
# Flash budget for .text: half of a 256 KiB part.
set(PARAKIN_FIRMWARE_MAX_TEXT 131072)

add_test(NAME firmware_arm_size
  COMMAND ${PARAKIN_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/build_and_size.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/fdp_float.cpp ${PROJECT_SOURCE_DIR}/include
          ${_eigen_inc} ${CMAKE_CURRENT_BINARY_DIR}/arm ${PARAKIN_FIRMWARE_MAX_TEXT})
set_tests_properties(firmware_arm_size PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# firmware_qemu: the estimation cycle in float on an emulated Cortex-M4F (QEMU mps2-an386,
# semihosting, -icount shift=0), every cycle compared with the double reference on the host
# (firmware_host). Skipped (not failed) without the toolchain or qemu-system-arm.
add_executable(firmware_host firmware_host.cpp)
target_include_directories(firmware_host PRIVATE ${PROJECT_SOURCE_DIR}/examples/firmware)
target_link_libraries(firmware_host PRIVATE parakin::core parakin_warnings)
add_test(NAME firmware_qemu
  COMMAND ${PARAKIN_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/run_on_qemu.sh
          $<TARGET_FILE:firmware_host> ${PROJECT_SOURCE_DIR}/include ${_eigen_inc}
          ${PROJECT_SOURCE_DIR}/examples/firmware ${CMAKE_CURRENT_BINARY_DIR}/qemu ${PARAKIN_FIRMWARE_MAX_TEXT})
set_tests_properties(firmware_qemu PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200 COST 200)
