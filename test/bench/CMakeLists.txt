# Benchmarks (Google Benchmark; Debian libbenchmark-dev). Not tests: nothing here asserts a
# time. Run a Release build: build/test/bench/bench_fdp (results: RESULTS.md beside this).
find_package(benchmark REQUIRED)
add_executable(bench_fdp bench_fdp.cpp)
target_link_libraries(bench_fdp PRIVATE parakin::core parakin_warnings benchmark::benchmark)
add_executable(bench_screw bench_screw.cpp)
target_link_libraries(bench_screw PRIVATE parakin::core parakin_warnings benchmark::benchmark)
