# SPDX-License-Identifier: BSD-3-Clause
# A project that uses parakin the way a user would: from an installed package.
cmake_minimum_required(VERSION 3.25)
project(parakin_consumer LANGUAGES CXX)

find_package(parakin ${PARAKIN_EXPECT_VERSION} CONFIG REQUIRED)
if(PARAKIN_STAGE)
  cmake_path(IS_PREFIX PARAKIN_STAGE "${parakin_DIR}" NORMALIZE _from_stage)
  if(NOT _from_stage)
    message(FATAL_ERROR "parakin found at ${parakin_DIR}, not in ${PARAKIN_STAGE}")
  endif()
endif()
message(STATUS "parakin ${parakin_VERSION} from ${parakin_DIR} (io: ${parakin_HAS_IO})")

add_executable(parakin_consumer main.cpp)
target_link_libraries(parakin_consumer PRIVATE parakin::core parakin::analysis)

# parakin::io (model files, yaml-cpp) when the installed package has it.
if(parakin_HAS_IO)
  add_executable(parakin_consumer_io main_io.cpp)
  target_link_libraries(parakin_consumer_io PRIVATE parakin::io)
endif()
