# SPDX-License-Identifier: BSD-3-Clause
# hcd's ROS 2 topics over DDS (docs/ros2.md): built when Eclipse Cyclone DDS (Debian's
# cyclonedds-dev and cyclonedds-tools, for idlc) is found. The messages are declared in
# ros2_msgs.idl under their ROS 2 DDS names; idlc generates their C types and descriptors,
# without XTypes type information, as ROS 2's rmw_cyclonedds_cpp (matching is by type name).
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(STATUS "parakin: Cyclone DDS not found, hcd without ROS 2 topics (install cyclonedds-dev cyclonedds-tools)")
  return()
endif()

enable_language(C)  # idlc generates C
idlc_generate(TARGET parakin_ros2_msgs FILES ${CMAKE_CURRENT_SOURCE_DIR}/ros2_msgs.idl NO_TYPE_INFO
              DEFAULT_EXTENSIBILITY final)

# The generated types as a library of objects (ros2_msgs.h), for the publisher and for
# C++ subscribers (hcd_timing).
add_library(parakin_ros2_types STATIC)
target_link_libraries(parakin_ros2_types PRIVATE parakin_ros2_msgs PUBLIC CycloneDDS::ddsc)
target_include_directories(parakin_ros2_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})

add_library(parakin_hcd_ros2 STATIC publisher.cpp)
target_include_directories(parakin_hcd_ros2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(parakin_hcd_ros2 PUBLIC parakin_hcd parakin_ros2_types PRIVATE parakin_warnings)
target_compile_definitions(parakin_hcd_ros2 PUBLIC PARAKIN_HAVE_ROS2)
