# CLI tests of the `parakin` tool: test_cli.py (python3 standard library), one ctest entry
# per test function of the script (cli_<name>, e.g. cli_fdp_333), listed at configure time.
if(NOT TARGET parakin)
  return()
endif()
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  message(STATUS "parakin: python3 not found, test/cli skipped")
  return()
endif()

set(_cli_script ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.py)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_cli_script})
execute_process(COMMAND ${Python3_EXECUTABLE} ${_cli_script} --list
                OUTPUT_VARIABLE _cli_tests RESULT_VARIABLE _cli_rc)
if(NOT _cli_rc EQUAL 0)
  message(FATAL_ERROR "test/cli: ${_cli_script} --list failed")
endif()
string(STRIP "${_cli_tests}" _cli_tests)
string(REPLACE "\n" ";" _cli_tests "${_cli_tests}")
foreach(t IN LISTS _cli_tests)
  add_test(NAME cli_${t}
    COMMAND ${Python3_EXECUTABLE} ${_cli_script} $<TARGET_FILE:parakin> ${PROJECT_SOURCE_DIR}/models ${t})
  set_tests_properties(cli_${t} PROPERTIES TIMEOUT 120 LABELS cli)
endforeach()

# test_calibration_cli.py: parakin simulate / calibrate, where they are built (Ceres).
if(TARGET parakin::calibration)
  set(_cal_script ${CMAKE_CURRENT_SOURCE_DIR}/test_calibration_cli.py)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_cal_script})
  execute_process(COMMAND ${Python3_EXECUTABLE} ${_cal_script} --list
                  OUTPUT_VARIABLE _cal_tests RESULT_VARIABLE _cal_rc)
  if(NOT _cal_rc EQUAL 0)
    message(FATAL_ERROR "test/cli: ${_cal_script} --list failed")
  endif()
  string(STRIP "${_cal_tests}" _cal_tests)
  string(REPLACE "\n" ";" _cal_tests "${_cal_tests}")
  foreach(t IN LISTS _cal_tests)
    add_test(NAME cli_calibration_${t}
      COMMAND ${Python3_EXECUTABLE} ${_cal_script} $<TARGET_FILE:parakin> ${PROJECT_SOURCE_DIR}/models ${t})
    set_tests_properties(cli_calibration_${t} PROPERTIES TIMEOUT 300 LABELS cli)
  endforeach()
endif()
