# SPDX-License-Identifier: BSD-3-Clause
# hcd's ROS 2 topics (docs/ros2.md), where hcd is built with Cyclone DDS. On loopback only,
# with unicast discovery (CYCLONEDDS_URI set by each test), each run on a domain of its own.
#   test_ros2_publisher: the publisher thread against a running loop (a stalled publisher).
#   ros2_<Class>.<test>: test_ros2.py's plain DDS subscribers (PyPI cyclonedds in .venv;
#     exit 77, skipped, without it), one ctest entry per test.
#   test_ros2_config: the ros2: configuration section (with or without Cyclone DDS).
if(TARGET parakin_hcd)
  parakin_add_test(test_ros2_config LIBS parakin_hcd)
endif()
if(NOT TARGET parakin_hcd_ros2)
  return()
endif()

set(loopback_only "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name='lo'/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address='127.0.0.1'/></Peers><ParticipantIndex>auto</ParticipantIndex></Discovery></Domain></CycloneDDS>")

# As parakin_add_test, with the loopback configuration in every test's environment.
add_executable(test_ros2_publisher test_ros2_publisher.cpp)
target_compile_options(test_ros2_publisher PRIVATE $<$<CONFIG:Release>:-O2>)
target_link_libraries(test_ros2_publisher PRIVATE parakin_hcd_ros2 parakin_warnings GTest::gtest_main)
gtest_discover_tests(test_ros2_publisher DISCOVERY_TIMEOUT 60
                     PROPERTIES ENVIRONMENT "CYCLONEDDS_URI=${loopback_only}" LABELS ros2)

# Without .venv (scripts/setup.sh) the system's python3 runs them: skipped, unless it has cyclonedds.
if(EXISTS ${PARAKIN_VENV_PYTHON})
  set(PARAKIN_PYTHON_TESTS_WITH ${PARAKIN_VENV_PYTHON})
endif()
parakin_add_python_tests(${CMAKE_CURRENT_SOURCE_DIR}/test_ros2.py ros2_ ros2 120 $<TARGET_FILE:hcd>)
