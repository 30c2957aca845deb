# SPDX-License-Identifier: BSD-3-Clause
# hcd: the hand-controller daemon (docs/hcd.md) and hcdctl. parakin_hcd holds the loop and
# its parts so that tests can drive them with any device::Source.
find_package(Threads REQUIRED)
if(TARGET yaml-cpp::yaml-cpp)
  set(HCD_YAML yaml-cpp::yaml-cpp)
else()
  set(HCD_YAML yaml-cpp)
endif()

add_library(parakin_hcd STATIC loop.cpp config.cpp backends.cpp control.cpp request.cpp)
target_include_directories(parakin_hcd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(parakin_hcd
  PUBLIC parakin::core parakin::io parakin::driver_sim parakin::driver_replay Threads::Threads
  PUBLIC parakin_cli_numbers
  PRIVATE ${HCD_YAML} parakin_warnings)

# The socketcan backend, where drivers/socketcan is part of the build.
if(TARGET parakin::driver_socketcan)
  target_link_libraries(parakin_hcd PUBLIC parakin::driver_socketcan)
  target_compile_definitions(parakin_hcd PRIVATE PARAKIN_HAVE_SOCKETCAN)
endif()

# The canopen backend, where drivers/canopen is part of the build.
if(TARGET parakin::driver_canopen)
  target_link_libraries(parakin_hcd PUBLIC parakin::driver_canopen)
  target_compile_definitions(parakin_hcd PRIVATE PARAKIN_HAVE_CANOPEN)
endif()

# The ROS 2 topics, where Cyclone DDS is found (ros2/).
add_subdirectory(ros2)

add_executable(hcd main.cpp)
target_link_libraries(hcd PRIVATE parakin_hcd parakin_warnings)
if(TARGET parakin_hcd_ros2)
  target_link_libraries(hcd PRIVATE parakin_hcd_ros2)
endif()

add_executable(hcdctl hcdctl.cpp)
target_link_libraries(hcdctl PRIVATE parakin_hcd parakin_warnings)

if(PARAKIN_INSTALL)
  include(GNUInstallDirs)
  install(TARGETS hcd hcdctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(PROGRAMS ${PROJECT_SOURCE_DIR}/apps/hcview/hcview DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES hcd.service DESTINATION ${CMAKE_INSTALL_DATADIR}/parakin)
endif()
