# One executable per test file. parakin_add_test(<name> [LIBS <targets>...]) builds <name>.cpp.
function(parakin_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/test)
  target_link_libraries(${name} PRIVATE parakin::core parakin_warnings GTest::gtest_main ${ARG_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

parakin_add_test(test_forward)
parakin_add_test(test_newton)

if(TARGET parakin::io)
  parakin_add_test(test_model_file LIBS parakin::io)
  target_compile_definitions(test_model_file PRIVATE PARAKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

# Closed-form FDP property suite and its no-allocation proof (test/support: generators,
# dense-scan reference solver). The ceres::Jet instantiation only where Ceres is installed.
parakin_add_test(test_fdp_properties)
find_package(Ceres QUIET)
if(Ceres_FOUND)
  target_compile_definitions(test_fdp_properties PRIVATE PARAKIN_TEST_HAVE_CERES)
  target_link_libraries(test_fdp_properties PRIVATE Ceres::ceres)
endif()
parakin_add_test(test_fdp_noalloc)
parakin_add_test(test_geometry)
parakin_add_test(test_fdp_inverse)
parakin_add_test(test_sim)
parakin_add_test(test_counts_log LIBS parakin::io)
parakin_add_test(test_fdp_222)
parakin_add_test(test_fdp_modes)
parakin_add_test(test_mode_tracking)
if(TARGET parakin::driver_socketcan)
  parakin_add_test(test_can_codec LIBS parakin::driver_socketcan)
endif()
parakin_add_test(test_stream_packet)
if(TARGET parakin_hcd)
  parakin_add_test(test_hcd_loop LIBS parakin_hcd)
endif()
if(TARGET hcd)
  # Runs the hcd executable (end to end over loopback UDP).
  parakin_add_test(test_hcd_e2e LIBS parakin_hcd)
  target_compile_definitions(test_hcd_e2e PRIVATE HCD_BINARY="$<TARGET_FILE:hcd>"
                                                  HCDCTL_BINARY="$<TARGET_FILE:hcdctl>")
  add_dependencies(test_hcd_e2e hcd hcdctl)
endif()

# Kinematic calibration (Ceres): only where parakin::calibration is built.
if(TARGET parakin::calibration AND TARGET parakin::io)
  parakin_add_test(test_calibration LIBS parakin::calibration parakin::io Ceres::ceres)
  target_compile_definitions(test_calibration PRIVATE PARAKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()
parakin_add_test(test_fault_parity)
parakin_add_test(test_fault_monitor)
# Screw theory (include/parakin/screw): screws, wrench systems, cases, velocity and statics.
parakin_add_test(test_screw)
parakin_add_test(test_screw_velocity)
parakin_add_test(test_screw_cases)
