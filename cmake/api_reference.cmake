# SPDX-License-Identifier: BSD-3-Clause
# The API reference, when Doxygen is found: target `docs` (not part of `all`) writes the HTML
# to build/docs/api; the ctest `api_reference` runs Doxygen and fails on any warning.
# In script mode (the test):
#   cmake -DDOXYGEN=<doxygen> -DDOXYFILE=<Doxyfile> -DLOG=<warnings.log> -P api_reference.cmake
if(CMAKE_SCRIPT_MODE_FILE)
  cmake_minimum_required(VERSION 3.25)
  get_filename_component(log_dir ${LOG} DIRECTORY)
  file(MAKE_DIRECTORY ${log_dir})
  execute_process(COMMAND ${DOXYGEN} ${DOXYFILE} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR err)  # quiet on success: anything on stderr is a configuration problem
    message(FATAL_ERROR "api_reference: doxygen (exit ${rc}): ${err}")
  endif()
  file(READ ${LOG} warnings)
  if(warnings)
    string(REGEX MATCHALL "[^\n]*: warning: " lines "${warnings}")
    list(LENGTH lines n)
    message(NOTICE "${warnings}")
    message(FATAL_ERROR "api_reference: ${n} Doxygen warnings (above)")
  endif()
  message(STATUS "api_reference: no Doxygen warnings")
  return()
endif()

find_package(Doxygen QUIET)
if(NOT DOXYGEN_FOUND)
  return()
endif()
set(PARAKIN_API_OUTPUT ${PROJECT_BINARY_DIR}/docs)
configure_file(${PROJECT_SOURCE_DIR}/docs/Doxyfile.in ${PARAKIN_API_OUTPUT}/Doxyfile @ONLY)
add_custom_target(docs
  COMMAND ${DOXYGEN_EXECUTABLE} ${PARAKIN_API_OUTPUT}/Doxyfile
  COMMENT "API reference in ${PARAKIN_API_OUTPUT}/api (warnings: ${PARAKIN_API_OUTPUT}/warnings.log)"
  VERBATIM)
if(PARAKIN_BUILD_TESTS)
  add_test(NAME api_reference
    COMMAND ${CMAKE_COMMAND} -DDOXYGEN=${DOXYGEN_EXECUTABLE} -DDOXYFILE=${PARAKIN_API_OUTPUT}/Doxyfile
            -DLOG=${PARAKIN_API_OUTPUT}/warnings.log -P ${CMAKE_CURRENT_LIST_FILE})
endif()
