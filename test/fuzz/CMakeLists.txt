# SPDX-License-Identifier: BSD-3-Clause
# Fuzz targets, one per parser of outside input. Each is built with clang++ and libFuzzer
# (-fsanitize=fuzzer,address,undefined), even when the project compiler is GCC, when such a
# clang links (Debian: clang, libclang-rt-14-dev); otherwise, and under PARAKIN_SANITIZE
# (the asan preset, whose sanitizers then apply), with the project compiler and
# replay_main.cpp, which replays the corpus and runs seeded random mutations of it. Every
# target <name> has two tests:
#   <name>_run     a bounded fuzzing run (200000 inputs or 20 s, whichever comes first)
#   <name>_replay  the seed corpus, test/fuzz/corpus/<name without fuzz_> (make_*_seeds.py)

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
    get_target_property(_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer)
    message(STATUS "parakin: fuzz targets with libFuzzer (${PARAKIN_CLANGXX})")
  endif()
endif()
if(NOT _libfuzzer)
  message(STATUS "parakin: fuzz targets as corpus replayers (project compiler, replay_main.cpp)")
endif()

# One fuzz target <name> from <name>.cpp (it defines LLVMFuzzerTestOneInput), and its tests.
#   parakin_add_fuzzer(<name> [SOURCES <files>...] [CLANG_SOURCES <files>...]
#                      [INCLUDES <dirs>...] [LIBS <targets>...] [CLANG_FLAGS <flags>...]
#                      [MAX_LEN <bytes>])
#   SOURCES        project sources compiled into the target in both builds
#   CLANG_SOURCES  project sources the libFuzzer build compiles itself (so that they are
#                  instrumented) and the replay build takes from LIBS instead
#   INCLUDES       include directories besides include/ (and Eigen's)
#   LIBS           what the replay build links besides parakin::core
#   CLANG_FLAGS    the libFuzzer build's definitions and libraries (-DNAME=VALUE, -lyaml-cpp)
#   MAX_LEN        the longest input <name>_run generates (default 2048)
function(parakin_add_fuzzer name)
  cmake_parse_arguments(ARG "" "MAX_LEN" "SOURCES;CLANG_SOURCES;INCLUDES;LIBS;CLANG_FLAGS" ${ARGN})
  if(NOT ARG_MAX_LEN)
    set(ARG_MAX_LEN 2048)
  endif()
  set(harness ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  string(REGEX REPLACE "^fuzz_" "" corpus_name ${name})
  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${corpus_name})
  file(GLOB seed_files CONFIGURE_DEPENDS ${seeds}/*)

  if(_libfuzzer)
    set(sources ${harness} ${ARG_SOURCES} ${ARG_CLANG_SOURCES})
    # Rebuilt when any header of the project's include directories or beside a source changes.
    set(header_globs ${PROJECT_SOURCE_DIR}/include/*.hpp)
    foreach(dir IN LISTS ARG_INCLUDES)
      list(APPEND header_globs ${dir}/*.hpp)
    endforeach()
    foreach(source IN LISTS sources)
      get_filename_component(dir ${source} DIRECTORY)
      list(APPEND header_globs ${dir}/*.hpp)
    endforeach()
    file(GLOB_RECURSE headers ${header_globs})
    set(includes ${PROJECT_SOURCE_DIR}/include ${ARG_INCLUDES} ${_eigen_includes})
    list(TRANSFORM includes PREPEND -I)
    set(fuzzer ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer/${name})
    add_custom_command(OUTPUT ${fuzzer}
      COMMAND ${PARAKIN_CLANGXX} -std=c++17 -O1 -g -fno-omit-frame-pointer
              -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
              ${includes} ${sources} ${ARG_CLANG_FLAGS} -o ${fuzzer}
      DEPENDS ${sources} ${headers}
      COMMENT "Building ${name} with clang++ and libFuzzer"
      VERBATIM)
    add_custom_target(${name} ALL DEPENDS ${fuzzer})
  else()
    add_executable(${name} ${harness} ${ARG_SOURCES} replay_main.cpp)
    target_link_libraries(${name} PRIVATE parakin::core parakin_warnings ${ARG_LIBS})
    target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
    set(fuzzer $<TARGET_FILE:${name}>)
  endif()

  # libFuzzer adds what it finds to the first directory: a scratch one in the build tree.
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus_${corpus_name})
  file(MAKE_DIRECTORY ${scratch})
  add_test(NAME ${name}_run
           COMMAND ${fuzzer} -runs=200000 -seed=1 -max_len=${ARG_MAX_LEN} -max_total_time=20 -print_final_stats=1
                   ${scratch} ${seeds})
  add_test(NAME ${name}_replay COMMAND ${fuzzer} ${seed_files})
  set_tests_properties(${name}_run ${name}_replay PROPERTIES TIMEOUT 120 LABELS fuzz)
endfunction()

set(_src ${PROJECT_SOURCE_DIR}/src)

# fuzz_can_codec: the CAN codec (drivers/socketcan, docs/can-frame-layout.md).
if(TARGET parakin_driver_socketcan)
  parakin_add_fuzzer(fuzz_can_codec
    SOURCES ${PROJECT_SOURCE_DIR}/drivers/socketcan/src/can_codec.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/drivers/socketcan/include)
endif()

# fuzz_canopen: the CANopen parsers (PDO decoding, EMCY, heartbeat, SDO replies) and
# candump -l lines.
if(TARGET parakin_driver_canopen)
  parakin_add_fuzzer(fuzz_canopen
    SOURCES ${PROJECT_SOURCE_DIR}/drivers/canopen/src/canopen_codec.cpp
            ${PROJECT_SOURCE_DIR}/drivers/socketcan/src/can_codec.cpp
            ${PROJECT_SOURCE_DIR}/drivers/replay/candump.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/drivers/socketcan/include ${PROJECT_SOURCE_DIR}/drivers/canopen/include
             ${PROJECT_SOURCE_DIR}/drivers/replay/include ${PROJECT_SOURCE_DIR}/test)
endif()

# fuzz_packet: the stream's pose (versions 1, 2) and stats packet decoders and the C++
# client's sequence accounting (include/parakin/stream, header-only).
parakin_add_fuzzer(fuzz_packet)

# fuzz_recording: hcd recordings (drivers/replay/recording.cpp, docs/protocol.md).
if(TARGET parakin_driver_replay)
  parakin_add_fuzzer(fuzz_recording
    CLANG_SOURCES ${PROJECT_SOURCE_DIR}/drivers/replay/recording.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/drivers/replay/include
    LIBS parakin::driver_replay
    CLANG_FLAGS -pthread
    MAX_LEN 4096)
endif()

if(TARGET parakin_io)
  # yaml-cpp itself is not instrumented: the libFuzzer build links the installed library.
  # fuzz_model_file: model files (parse_any_model, format_model; docs/model-file.md).
  parakin_add_fuzzer(fuzz_model_file
    CLANG_SOURCES ${_src}/io/model_file.cpp ${_src}/io/atomic_file.cpp ${_src}/io/yaml_document.cpp
    LIBS parakin::io
    CLANG_FLAGS -lyaml-cpp
    MAX_LEN 8192)
  # fuzz_counts_log: counts logs (CountsLogReader, format_counts_log).
  parakin_add_fuzzer(fuzz_counts_log
    CLANG_SOURCES ${_src}/io/counts_log.cpp ${_src}/io/atomic_file.cpp
    LIBS parakin::io
    MAX_LEN 4096)
endif()

# fuzz_json_lines: the JSON-lines loop of parakin fdp / ik / screws (apps/parakin/json_lines.hpp).
if(TARGET parakin AND TARGET parakin_io)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(CLI11 REQUIRED)
  parakin_add_fuzzer(fuzz_json_lines
    SOURCES ${PROJECT_SOURCE_DIR}/apps/parakin/command.cpp
    CLANG_SOURCES ${_src}/io/model_file.cpp ${_src}/io/model_source.cpp ${_src}/io/atomic_file.cpp
                  ${_src}/io/yaml_document.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/apps/parakin ${PROJECT_SOURCE_DIR}/apps/common
    LIBS parakin::io nlohmann_json::nlohmann_json CLI11::CLI11
    CLANG_FLAGS -DPARAKIN_SHIPPED_MODELS_DIR="${PROJECT_SOURCE_DIR}/models" -lyaml-cpp
    MAX_LEN 4096)
endif()

# fuzz_control_request: hcd's control request lines (apps/hcd/request.cpp).
# fuzz_hcd_config: hcd's YAML configuration (apps/hcd/config.cpp, docs/hcd.md).
if(TARGET hcd)
  parakin_add_fuzzer(fuzz_control_request
    SOURCES ${PROJECT_SOURCE_DIR}/apps/hcd/request.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/apps/hcd
    MAX_LEN 512)
  parakin_add_fuzzer(fuzz_hcd_config
    CLANG_SOURCES ${PROJECT_SOURCE_DIR}/apps/hcd/config.cpp ${PROJECT_SOURCE_DIR}/apps/common/numbers.cpp
                  ${_src}/io/atomic_file.cpp ${_src}/io/yaml_document.cpp
                  ${PROJECT_SOURCE_DIR}/drivers/canopen/src/canopen_codec.cpp
                  ${PROJECT_SOURCE_DIR}/drivers/socketcan/src/can_codec.cpp
    INCLUDES ${PROJECT_SOURCE_DIR}/apps/hcd ${PROJECT_SOURCE_DIR}/apps/common
             ${PROJECT_SOURCE_DIR}/drivers/canopen/include ${PROJECT_SOURCE_DIR}/drivers/socketcan/include
             ${PROJECT_SOURCE_DIR}/drivers/sim/include ${PROJECT_SOURCE_DIR}/drivers/replay/include
    LIBS parakin_hcd
    CLANG_FLAGS -DPARAKIN_HAVE_CANOPEN -lyaml-cpp
    MAX_LEN 4096)
endif()
