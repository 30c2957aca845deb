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
