# SPDX-License-Identifier: BSD-3-Clause
# packaging: install this build into a staging prefix inside the build tree, then
# configure, build and run test/packaging/consumer against the installed package only.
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
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_packaging_test.cmake)
set_tests_properties(packaging PROPERTIES TIMEOUT 600)
