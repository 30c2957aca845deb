# SPDX-License-Identifier: BSD-3-Clause
# test_canopen_codec, test_candump: the CANopen messages and decoder, candump -l lines (no
# kernel needed).
# socketcan_vcan_vm: the socketcan backend against a real kernel's CAN stack, in a QEMU VM
# (run_vcan_vm.sh). SKIP (77) only when QEMU or a kernel image is missing. The test program
# is linked statically (the initramfs has no libraries), which sanitizer builds cannot do.
if(NOT TARGET parakin_driver_socketcan)
  return()
endif()
# The CANopen codec and decoder, and candump -l lines, without a kernel.
parakin_add_test(test_candump LIBS parakin::driver_replay)
if(TARGET parakin_driver_canopen)
  parakin_add_test(test_canopen_codec LIBS parakin::driver_canopen)
endif()
if(PARAKIN_SANITIZE)
  message(STATUS "parakin: socketcan_vcan_vm not built with PARAKIN_SANITIZE (needs a static binary)")
  return()
endif()
add_executable(vcan_test vcan_test.cpp)
target_link_libraries(vcan_test PRIVATE parakin::driver_socketcan parakin_warnings)
target_include_directories(vcan_test PRIVATE ${PROJECT_SOURCE_DIR}/test)
target_link_options(vcan_test PRIVATE -static)
add_test(NAME socketcan_vcan_vm
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vcan_vm.sh $<TARGET_FILE:vcan_test> ${CMAKE_CURRENT_BINARY_DIR}/vm)
set_tests_properties(socketcan_vcan_vm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 150 COST 60)

# canopen_vm: hcd's canopen backend against simulated CiA 401 nodes (the Python canopen
# package from .venv) and the socketcan backend against cansend, in a QEMU VM running the
# host's programs over 9p (run_canopen_vm.sh). SKIP (77) when QEMU, the kernel image, the
# package or can-utils is missing.
if(TARGET hcd AND TARGET parakin_driver_canopen)
  add_test(NAME canopen_vm
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_canopen_vm.sh $<TARGET_FILE:hcd> ${PARAKIN_VENV_PYTHON}
                   ${CMAKE_CURRENT_BINARY_DIR}/canopen_vm)
  set_tests_properties(canopen_vm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 COST 180)
endif()
