# SPDX-License-Identifier: BSD-3-Clause
# fuzz_can_codec: the CAN codec under libFuzzer (clang -fsanitize=fuzzer,address,undefined),
# built with clang++ even when the project compiler is GCC. Without a clang that links
# libFuzzer (Debian: clang, libclang-rt-14-dev), the same target is built with the project
# compiler and replay_main.cpp, which replays the corpus and runs seeded random mutations.
#   fuzz_can_codec_run     a bounded fuzzing run (200000 inputs or 20 s, whichever comes first)
#   fuzz_can_codec_replay  the seed corpus (test/fuzz/corpus/can_codec, make_can_seeds.py)
if(NOT TARGET parakin_driver_socketcan)
  return()
endif()

set(_fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_can_codec.cpp
                  ${PROJECT_SOURCE_DIR}/drivers/socketcan/src/can_codec.cpp)
set(_seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/can_codec)
file(GLOB _seed_files ${_seeds}/*)

option(PARAKIN_FUZZ_WITH_CLANG "Build fuzz targets with clang++ and libFuzzer when it works" ON)
find_program(PARAKIN_CLANGXX NAMES clang++ clang++-14)
set(_libfuzzer OFF)
if(PARAKIN_FUZZ_WITH_CLANG AND PARAKIN_CLANGXX AND NOT PARAKIN_SANITIZE)
  set(_probe ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_probe.cpp)
  file(WRITE ${_probe} "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
  execute_process(COMMAND ${PARAKIN_CLANGXX} -fsanitize=fuzzer,address ${_probe} -o ${_probe}.out
                  RESULT_VARIABLE _probe_result OUTPUT_QUIET ERROR_QUIET)
  if(_probe_result EQUAL 0)
    set(_libfuzzer ON)
  endif()
endif()

if(_libfuzzer)
  get_target_property(_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  set(_includes ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/drivers/socketcan/include ${_eigen_includes})
  list(TRANSFORM _includes PREPEND -I)
  file(GLOB_RECURSE _fuzz_headers ${PROJECT_SOURCE_DIR}/include/parakin/device/*.hpp
       ${PROJECT_SOURCE_DIR}/drivers/socketcan/include/*.hpp)
  set(_fuzzer ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer/fuzz_can_codec)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer)
  add_custom_command(OUTPUT ${_fuzzer}
    COMMAND ${PARAKIN_CLANGXX} -std=c++17 -O1 -g -fno-omit-frame-pointer
            -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
            ${_includes} ${_fuzz_sources} -o ${_fuzzer}
    DEPENDS ${_fuzz_sources} ${_fuzz_headers}
    COMMENT "Building fuzz_can_codec with clang++ and libFuzzer"
    VERBATIM)
  add_custom_target(fuzz_can_codec ALL DEPENDS ${_fuzzer})
  message(STATUS "parakin: fuzz_can_codec with libFuzzer (${PARAKIN_CLANGXX})")
else()
  add_executable(fuzz_can_codec ${_fuzz_sources} replay_main.cpp)
  target_link_libraries(fuzz_can_codec PRIVATE parakin::core parakin_warnings)
  target_include_directories(fuzz_can_codec PRIVATE ${PROJECT_SOURCE_DIR}/drivers/socketcan/include)
  set(_fuzzer $<TARGET_FILE:fuzz_can_codec>)
  message(STATUS "parakin: fuzz_can_codec as a corpus replayer (no clang with libFuzzer)")
endif()

# libFuzzer adds what it finds to the first directory: a scratch one in the build tree.
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus_can_codec)
file(MAKE_DIRECTORY ${_scratch})
add_test(NAME fuzz_can_codec_run
         COMMAND ${_fuzzer} -runs=200000 -seed=1 -max_len=2048 -max_total_time=20 -print_final_stats=1
                 ${_scratch} ${_seeds})
add_test(NAME fuzz_can_codec_replay COMMAND ${_fuzzer} ${_seed_files})
set_tests_properties(fuzz_can_codec_run fuzz_can_codec_replay PROPERTIES TIMEOUT 120)

# fuzz_canopen: the CANopen parsers (PDO decoding, EMCY, heartbeat, SDO replies) and candump
# -l lines, built as fuzz_can_codec is.
#   fuzz_canopen_run     a bounded fuzzing run (200000 inputs or 20 s)
#   fuzz_canopen_replay  the seed corpus (test/fuzz/corpus/canopen, make_canopen_seeds.py)
if(TARGET parakin_driver_canopen)
  set(_canopen_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_canopen.cpp
                       ${PROJECT_SOURCE_DIR}/drivers/canopen/src/canopen_codec.cpp
                       ${PROJECT_SOURCE_DIR}/drivers/socketcan/src/can_codec.cpp
                       ${PROJECT_SOURCE_DIR}/drivers/replay/candump.cpp)
  set(_canopen_seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/canopen)
  file(GLOB _canopen_seed_files ${_canopen_seeds}/*)
  set(_canopen_include_dirs ${PROJECT_SOURCE_DIR}/drivers/socketcan/include ${PROJECT_SOURCE_DIR}/drivers/canopen/include
                            ${PROJECT_SOURCE_DIR}/drivers/replay/include ${PROJECT_SOURCE_DIR}/test)
  if(_libfuzzer)
    set(_canopen_includes ${PROJECT_SOURCE_DIR}/include ${_canopen_include_dirs} ${_eigen_includes})
    list(TRANSFORM _canopen_includes PREPEND -I)
    file(GLOB_RECURSE _canopen_headers ${PROJECT_SOURCE_DIR}/include/parakin/device/*.hpp
         ${PROJECT_SOURCE_DIR}/drivers/canopen/include/*.hpp ${PROJECT_SOURCE_DIR}/drivers/replay/include/*.hpp
         ${PROJECT_SOURCE_DIR}/test/can/rsi_two_nodes.hpp)
    set(_canopen_fuzzer ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer/fuzz_canopen)
    add_custom_command(OUTPUT ${_canopen_fuzzer}
      COMMAND ${PARAKIN_CLANGXX} -std=c++17 -O1 -g -fno-omit-frame-pointer
              -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
              ${_canopen_includes} ${_canopen_sources} -o ${_canopen_fuzzer}
      DEPENDS ${_canopen_sources} ${_canopen_headers}
      COMMENT "Building fuzz_canopen with clang++ and libFuzzer"
      VERBATIM)
    add_custom_target(fuzz_canopen ALL DEPENDS ${_canopen_fuzzer})
  else()
    add_executable(fuzz_canopen ${_canopen_sources} replay_main.cpp)
    target_link_libraries(fuzz_canopen PRIVATE parakin::core parakin_warnings)
    target_include_directories(fuzz_canopen PRIVATE ${_canopen_include_dirs})
    set(_canopen_fuzzer $<TARGET_FILE:fuzz_canopen>)
  endif()
  set(_canopen_scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus_canopen)
  file(MAKE_DIRECTORY ${_canopen_scratch})
  add_test(NAME fuzz_canopen_run
           COMMAND ${_canopen_fuzzer} -runs=200000 -seed=1 -max_len=2048 -max_total_time=20 -print_final_stats=1
                   ${_canopen_scratch} ${_canopen_seeds})
  add_test(NAME fuzz_canopen_replay COMMAND ${_canopen_fuzzer} ${_canopen_seed_files})
  set_tests_properties(fuzz_canopen_run fuzz_canopen_replay PROPERTIES TIMEOUT 120)
endif()
