find_package(GTest REQUIRED)
include(GoogleTest)
add_subdirectory(unit)
add_subdirectory(eval)       # fault_eval_quick (the fault monitor's evaluation table, short)

# Benchmarks: only when the directory exists and Google Benchmark is installed.
if(PARAKIN_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "parakin: Google Benchmark not found, test/bench skipped")
  endif()
endif()

add_subdirectory(compile)    # core_headers_strict, umbrella_header_complete
add_subdirectory(firmware)   # firmware_arm_size
if(PARAKIN_INSTALL)
  add_subdirectory(packaging)  # packaging
endif()
add_subdirectory(cli)          # cli_* (the parakin tool; needs PARAKIN_BUILD_APPS)
add_subdirectory(clients)      # clients_* (Python stream client, fake hcd, hcview)
add_subdirectory(can)          # socketcan_vcan_vm (the socketcan backend in a QEMU VM)
add_subdirectory(fuzz)         # fuzz_can_codec_run, fuzz_can_codec_replay (libFuzzer with clang)
