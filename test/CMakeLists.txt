# SPDX-License-Identifier: BSD-3-Clause
find_package(GTest REQUIRED)
include(GoogleTest)

# One ctest entry per test of a Python script that lists its tests with `--list` and runs
# one when given its name last: <prefix><name>, run as `python3 SCRIPT ARGS... NAME` (or by
# the interpreter in the variable PARAKIN_PYTHON_TESTS_WITH, when the caller sets it). Exit
# code 77 is a skip.
#   parakin_add_python_tests(SCRIPT PREFIX LABEL TIMEOUT [ARGS ...])
function(parakin_add_python_tests script prefix label timeout)
  find_package(Python3 COMPONENTS Interpreter)
  if(NOT Python3_Interpreter_FOUND)
    message(STATUS "parakin: python3 not found, ${script} skipped")
    return()
  endif()
  set(python ${Python3_EXECUTABLE})
  if(PARAKIN_PYTHON_TESTS_WITH)
    set(python ${PARAKIN_PYTHON_TESTS_WITH})
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${script})
  execute_process(COMMAND ${Python3_EXECUTABLE} ${script} --list OUTPUT_VARIABLE tests RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${script} --list failed")
  endif()
  string(STRIP "${tests}" tests)
  string(REPLACE "\n" ";" tests "${tests}")
  foreach(t IN LISTS tests)
    add_test(NAME ${prefix}${t} COMMAND ${python} ${script} ${ARGN} ${t})
    set_tests_properties(${prefix}${t} PROPERTIES TIMEOUT ${timeout} LABELS ${label} SKIP_RETURN_CODE 77)
  endforeach()
endfunction()
# The Python of the virtual environment scripts/setup.sh makes (.venv: PyPI packages Debian
# lacks). Tests that need one of those packages run with it and exit 77 (ctest SKIP) when
# it or the package is missing.
set(PARAKIN_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)

# One GoogleTest executable per test file: parakin_add_test(<name> [LIBS <targets>...]) builds
# <name>.cpp of the calling folder. Release builds compile tests at -O2.
function(parakin_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/test)
  target_compile_options(${name} PRIVATE $<$<CONFIG:Release>:-O2>)
  target_link_libraries(${name} PRIVATE parakin::core parakin_warnings GTest::gtest_main ${ARG_LIBS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(unit)         # the library: kinematics, screws, fault monitor, model files, codecs
add_subdirectory(integration)  # hcd: its loop on injected sources, the executable end to end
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
add_subdirectory(pipeline)     # pipeline_* (parakin monitor and hcd replay agree)
add_subdirectory(clients)      # clients_* (Python stream client, fake hcd, hcview)
add_subdirectory(ros2)         # test_ros2_publisher, ros2_* (hcd's ROS 2 topics; with Cyclone DDS)
add_subdirectory(python)       # python_* (the Python package: pytest, the example, pip install .)
add_subdirectory(can)          # socketcan_vcan_vm (the socketcan backend in a QEMU VM)
add_subdirectory(fuzz)         # fuzz_<parser>_run, fuzz_<parser>_replay (libFuzzer with clang)
