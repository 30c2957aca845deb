# Benchmarks (Google Benchmark; Debian libbenchmark-dev). Not tests: nothing here asserts a
# time. Run a Release build: build/test/bench/bench_fdp (results: RESULTS.md beside this).
find_package(benchmark REQUIRED)
add_executable(bench_fdp bench_fdp.cpp)
target_link_libraries(bench_fdp PRIVATE parakin::core parakin_warnings benchmark::benchmark)
if(TARGET parakin::driver_socketcan)
  add_executable(bench_can_codec bench_can_codec.cpp)
  target_link_libraries(bench_can_codec PRIVATE parakin::driver_socketcan parakin_warnings benchmark::benchmark)
endif()
