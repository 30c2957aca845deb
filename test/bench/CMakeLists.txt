# Benchmarks (Google Benchmark; Debian libbenchmark-dev). Not tests: nothing here asserts a
# time. Run a Release build: build/test/bench/bench_fdp (results: RESULTS.md beside this).
find_package(benchmark REQUIRED)
add_executable(bench_fdp bench_fdp.cpp)
target_link_libraries(bench_fdp PRIVATE parakin::core parakin_warnings benchmark::benchmark)

# bench_calibration: parakin::calibration (Ceres), complete model on 100 poses.
if(TARGET parakin::calibration AND TARGET parakin::io)
  add_executable(bench_calibration bench_calibration.cpp)
  target_link_libraries(bench_calibration PRIVATE parakin::calibration parakin::io parakin_warnings benchmark::benchmark)
  target_compile_definitions(bench_calibration PRIVATE PARAKIN_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
endif()
