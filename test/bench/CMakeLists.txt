# SPDX-License-Identifier: BSD-3-Clause
# Benchmarks (Google Benchmark; Debian libbenchmark-dev). Not tests: nothing here asserts a
# time. Run a Release build: build/test/bench/bench_fdp (results: RESULTS.md beside this).
find_package(benchmark REQUIRED)
add_executable(bench_fdp bench_fdp.cpp)
target_include_directories(bench_fdp PRIVATE ${PROJECT_SOURCE_DIR}/test)  # support/: the 3-4 designs
target_link_libraries(bench_fdp PRIVATE parakin::core parakin_warnings benchmark::benchmark)
if(TARGET parakin::driver_socketcan)
  add_executable(bench_can_codec bench_can_codec.cpp)
  target_link_libraries(bench_can_codec PRIVATE parakin::driver_socketcan parakin_warnings benchmark::benchmark)
endif()

# hcd: one cycle's compute (Google Benchmark) and the real loop's timing over a run
# (hcd_timing RATE SECONDS). Results: HCD_RESULTS.md.
if(TARGET parakin_hcd)
  add_executable(bench_hcd_cycle bench_hcd_cycle.cpp)
  target_link_libraries(bench_hcd_cycle PRIVATE parakin_hcd parakin_warnings benchmark::benchmark)
  target_compile_definitions(bench_hcd_cycle PRIVATE PARAKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
  add_executable(hcd_timing hcd_timing.cpp)
  target_link_libraries(hcd_timing PRIVATE parakin_hcd parakin_warnings)
  if(TARGET parakin_hcd_ros2)
    target_link_libraries(hcd_timing PRIVATE parakin_hcd_ros2)  # DDS off and on, side by side
  endif()
endif()

# bench_calibration: parakin::calibration (Ceres), complete model on 100 poses.
if(TARGET parakin::calibration AND TARGET parakin::io)
  add_executable(bench_calibration bench_calibration.cpp)
  target_link_libraries(bench_calibration PRIVATE parakin::calibration parakin::io parakin_warnings benchmark::benchmark)
  target_compile_definitions(bench_calibration PRIVATE PARAKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()
add_executable(bench_monitor bench_monitor.cpp)
target_link_libraries(bench_monitor PRIVATE parakin::core parakin_warnings benchmark::benchmark)
add_executable(bench_screw bench_screw.cpp)
target_link_libraries(bench_screw PRIVATE parakin::core parakin_warnings benchmark::benchmark)

# bench_python.py's C++ side: fdp over the same samples the Python module is timed on.
add_executable(bench_python_fdp bench_python_fdp.cpp)
target_link_libraries(bench_python_fdp PRIVATE parakin::core parakin_warnings)
