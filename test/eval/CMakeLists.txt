# Fault monitor evaluation (issue 4, section 4). The full tables by hand (docs/fault-monitor.md):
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
