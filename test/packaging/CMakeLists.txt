# SPDX-License-Identifier: BSD-3-Clause
# packaging: install this build into a staging prefix inside the build tree, then
# configure, build and run test/packaging/consumer against the installed package only.
# Where the compiled Python module is built, the interpreter it is for (the one
# python/CMakeLists.txt found) imports the installed package.
set(_packaging_python "")
if(TARGET parakin_python)
  find_package(Python COMPONENTS Interpreter QUIET)
  set(_packaging_python ${Python_EXECUTABLE})
endif()
add_test(NAME packaging
  COMMAND ${CMAKE_COMMAND}
          -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}
          -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DEXAMPLES_DIR=${PROJECT_SOURCE_DIR}/examples
          -DCONFIG=$<CONFIG>
          "-DGENERATOR=${CMAKE_GENERATOR}"
          -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
          -DEXPECT_VERSION=${PROJECT_VERSION}
          "-DSANITIZE=${PARAKIN_SANITIZE}"
          "-DPYTHON=${_packaging_python}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_packaging_test.cmake)
set_tests_properties(packaging PROPERTIES TIMEOUT 1200 COST 240)
