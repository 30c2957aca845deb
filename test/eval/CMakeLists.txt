# SPDX-License-Identifier: BSD-3-Clause
# Fault monitor evaluation. The full tables by hand (docs/fault-monitor.md):
#   build/test/eval/eval_monitor --trials 12 --hours 0.5 > table.md
#   build/test/eval/eval_monitor --trials 12 --hours 0.5 \
#       --device-model models/rsi-thesis-complete.yaml --calibrate improved > model-error.md
# ctest runs a short version that checks the bias >= 20 count targets and the false alarms.
add_executable(eval_monitor eval_monitor.cpp)
target_link_libraries(eval_monitor PRIVATE parakin::core parakin_warnings)
if(TARGET parakin::calibration AND TARGET parakin::io)
  # The model-error run calibrates the simulated device first (--calibrate).
  target_link_libraries(eval_monitor PRIVATE parakin::calibration parakin::io)
  target_compile_definitions(eval_monitor PRIVATE PARAKIN_EVAL_CALIBRATION)
endif()
add_test(NAME fault_eval_quick COMMAND eval_monitor --trials 2 --hours 0.02 --check)
set_tests_properties(fault_eval_quick PROPERTIES TIMEOUT 300)

# 2-2-2 designs with many real assembly modes (Table 2.4): the search that found the
# fixtures of test/support/constructed_designs.hpp. By hand:
#   build/test/eval/search_modes --kind RRR --seed 1 --seconds 600
add_executable(search_modes search_modes.cpp)
target_include_directories(search_modes PRIVATE ${PROJECT_SOURCE_DIR}/test)
target_link_libraries(search_modes PRIVATE parakin::core parakin_warnings)

# Warm-started Newton against the closed form with mode tracking near uncertainty
# configurations (table in test/bench/RESULTS.md). The full table by hand:
#   build/test/eval/eval_mode_tracking --configurations 20 --trajectories 10
add_executable(eval_mode_tracking eval_mode_tracking.cpp)
target_link_libraries(eval_mode_tracking PRIVATE parakin::core parakin_warnings)
add_test(NAME mode_tracking_eval_quick COMMAND eval_mode_tracking --configurations 3 --trajectories 3 --check)
set_tests_properties(mode_tracking_eval_quick PROPERTIES TIMEOUT 300)

# The streamed estimate (filtered pose and covariance) against simulator truth beside the
# peer, the closed form on 5-sample averages (table in docs/estimation.md). By hand:
#   build/test/eval/eval_estimator --minutes 10
add_executable(eval_estimator eval_estimator.cpp)
target_link_libraries(eval_estimator PRIVATE parakin::core parakin::driver_sim parakin_warnings)
add_test(NAME estimator_eval_quick COMMAND eval_estimator --minutes 2 --check)  # each fault kind once
set_tests_properties(estimator_eval_quick PROPERTIES TIMEOUT 300)

# Round trip of the closed-form FDP for every sensing case (table in docs/limits.md): the
# true mode among the answers within 1e-6. ctest: 10^4 poses per case. By hand:
#   build/test/eval/eval_fdp_round_trip --poses 1000000
add_executable(eval_fdp_round_trip eval_fdp_round_trip.cpp)
target_include_directories(eval_fdp_round_trip PRIVATE ${PROJECT_SOURCE_DIR}/test)
target_link_libraries(eval_fdp_round_trip PRIVATE parakin::core parakin_warnings)
add_test(NAME fdp_round_trip COMMAND eval_fdp_round_trip --check --max-misses 0)
set_tests_properties(fdp_round_trip PROPERTIES TIMEOUT 300)
