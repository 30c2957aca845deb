# SPDX-License-Identifier: BSD-3-Clause
# CLI tests of the `parakin` tool (python3 standard library), one ctest entry per test
# function (cli_<name>, e.g. cli_fdp_333): test_cli.py, and test_calibration_cli.py and
# test_report_render.py for parakin simulate / calibrate / capture where they are built (Ceres).
if(NOT TARGET parakin)
  return()
endif()
set(_args $<TARGET_FILE:parakin> ${PROJECT_SOURCE_DIR}/models)
parakin_add_python_tests(${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py cli_ cli 120 ${_args})
if(TARGET parakin::calibration)
  parakin_add_python_tests(${CMAKE_CURRENT_SOURCE_DIR}/test_calibration_cli.py cli_calibration_ cli 300 ${_args})
  # The calibration report rendered in headless Chromium; the screenshot stays in
  # build/test/cli/artefacts/ (skipped without chromium).
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME cli_report_render COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_render.py
             ${_args} ${CMAKE_CURRENT_BINARY_DIR}/artefacts)
    set_tests_properties(cli_report_render PROPERTIES TIMEOUT 300 LABELS cli SKIP_RETURN_CODE 77)
  endif()
endif()

# The bad-input sweep (test/sweep/sweep.py, docs/limits.md): fails on any crash, hang, lost
# file or accepted nonsense.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND AND TARGET hcd AND TARGET hcdctl AND TARGET parakin::calibration)
  add_test(NAME sweep COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/test/sweep/sweep.py
           $<TARGET_FILE:parakin> $<TARGET_FILE:hcd> $<TARGET_FILE:hcdctl> ${PROJECT_SOURCE_DIR}/models)
  set_tests_properties(sweep PROPERTIES TIMEOUT 300 LABELS cli)
endif()
