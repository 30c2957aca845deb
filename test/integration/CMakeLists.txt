# SPDX-License-Identifier: BSD-3-Clause
# The daemon's integration tests: hcd's loop on injected sources, cycle by cycle
# (test_hcd_loop), and the hcd executable end to end over loopback UDP (test_hcd_e2e).

if(TARGET parakin_hcd)
  parakin_add_test(test_hcd_loop LIBS parakin_hcd)
  target_compile_definitions(test_hcd_loop PRIVATE PARAKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()
if(TARGET hcd)
  parakin_add_test(test_hcd_e2e LIBS parakin_hcd)
  target_compile_definitions(test_hcd_e2e PRIVATE HCD_BINARY="$<TARGET_FILE:hcd>"
                                                  HCDCTL_BINARY="$<TARGET_FILE:hcdctl>")
  add_dependencies(test_hcd_e2e hcd hcdctl)
endif()

