# SPDX-License-Identifier: BSD-3-Clause
# The house style. When clang-format is found: target `format` (not part of `all`) formats
# every C++ source with .clang-format; the ctest `source_format` fails on a file that is
# not formatted. When clang-tidy is found: the ctest `clang_tidy_core` runs .clang-tidy's
# checks on the core headers, instantiated for double and float by
# test/compile/core_headers_strict.cpp, and fails on any finding. The style was fixed with clang-format 14 (Debian 12); another major
# version formats some constructs differently, so the test skips there.
# In script mode (the test and the target):
#   cmake -DCLANG_FORMAT=<clang-format> -DSOURCE_DIR=<repository> [-DFIX=ON] -P style.cmake
set(parakin_style_version 14)
if(CMAKE_SCRIPT_MODE_FILE)
  cmake_minimum_required(VERSION 3.25)
  execute_process(COMMAND ${CLANG_FORMAT} --version OUTPUT_VARIABLE version)
  if(NOT version MATCHES "version ${parakin_style_version}\\.")
    message(STATUS "source_format: skipped: the style is clang-format ${parakin_style_version}'s, found ${version}")
    return()
  endif()
  set(patterns)
  foreach(dir include src drivers apps test examples python)
    foreach(ext hpp cpp h)
      list(APPEND patterns ${SOURCE_DIR}/${dir}/*.${ext})
    endforeach()
  endforeach()
  file(GLOB_RECURSE files ${patterns})
  list(SORT files)
  if(FIX)
    execute_process(COMMAND ${CLANG_FORMAT} -i ${files} RESULT_VARIABLE rc)
    return()
  endif()
  execute_process(COMMAND ${CLANG_FORMAT} --dry-run --Werror ${files} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REGEX MATCHALL "[^\n:]+:[0-9]+:[0-9]+: error: code should be clang-formatted" lines "${err}")
    set(bad)
    foreach(line IN LISTS lines)
      string(REGEX REPLACE ":[0-9]+:[0-9]+: error: .*" "" file "${line}")
      list(APPEND bad ${file})
    endforeach()
    list(REMOVE_DUPLICATES bad)
    list(LENGTH bad n)
    list(JOIN bad "\n  " names)
    message(FATAL_ERROR "source_format: ${n} files not formatted (cmake --build build --target format):\n  ${names}")
  endif()
  list(LENGTH files n)
  message(STATUS "source_format: ${n} files formatted")
  return()
endif()

find_program(PARAKIN_CLANG_FORMAT NAMES clang-format-${parakin_style_version} clang-format)
if(NOT PARAKIN_CLANG_FORMAT)
  return()
endif()
add_custom_target(format
  COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${PARAKIN_CLANG_FORMAT} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DFIX=ON
          -P ${CMAKE_CURRENT_LIST_FILE}
  COMMENT "clang-format on every C++ source"
  VERBATIM)
if(PARAKIN_BUILD_TESTS)
  add_test(NAME source_format
    COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${PARAKIN_CLANG_FORMAT} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -P ${CMAKE_CURRENT_LIST_FILE})
  set_tests_properties(source_format PROPERTIES SKIP_REGULAR_EXPRESSION "source_format: skipped")
endif()

find_program(PARAKIN_CLANG_TIDY NAMES clang-tidy-${parakin_style_version} clang-tidy)
if(PARAKIN_CLANG_TIDY AND PARAKIN_BUILD_TESTS)
  get_target_property(_eigen_include Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  add_test(NAME clang_tidy_core
    COMMAND ${PARAKIN_CLANG_TIDY} --quiet --config-file=${PROJECT_SOURCE_DIR}/.clang-tidy
            ${PROJECT_SOURCE_DIR}/test/compile/core_headers_strict.cpp
            -- -std=c++17 -fno-exceptions -fno-rtti -I${PROJECT_SOURCE_DIR}/include -isystem ${_eigen_include})
  set_tests_properties(clang_tidy_core PROPERTIES TIMEOUT 1200 COST 150)
endif()
