# SPDX-License-Identifier: BSD-3-Clause
# Unit tests: the library's headers and compiled targets, one executable per file
# (parakin_add_test, test/CMakeLists.txt).

parakin_add_test(test_forward)
parakin_add_test(test_newton)
parakin_add_test(test_newton_scalars)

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
parakin_add_test(test_fdp_four)
if(TARGET parakin::driver_socketcan)
  parakin_add_test(test_can_codec LIBS parakin::driver_socketcan)
endif()
parakin_add_test(test_stream_packet)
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
parakin_add_test(test_screw_cases LIBS parakin::analysis)
parakin_add_test(test_screw_four LIBS parakin::analysis)
parakin_add_test(test_estimator LIBS parakin::driver_sim)
