# SPDX-License-Identifier: BSD-3-Clause
# Small programs to copy, built against an installed parakin (the packaging test builds and
# runs them): cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.25)
project(parakin_examples LANGUAGES CXX)

find_package(parakin 0.1 CONFIG REQUIRED)

add_executable(assembly_modes assembly_modes.cpp)
target_link_libraries(assembly_modes PRIVATE parakin::core)
add_executable(stream_receiver stream_receiver.cpp)
target_link_libraries(stream_receiver PRIVATE parakin::core)
if(parakin_HAS_CALIBRATION)
  add_executable(calibrate_simulated calibrate_simulated.cpp)
  target_link_libraries(calibrate_simulated PRIVATE parakin::calibration)
endif()
if(parakin_HAS_IO)
  add_executable(estimate_counts_log estimate_counts_log.cpp)
  target_link_libraries(estimate_counts_log PRIVATE parakin::io)
endif()
