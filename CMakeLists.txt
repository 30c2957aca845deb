# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.25)
project(parakin VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PARAKIN_BUILD_TESTS "Build the tests" ON)
option(PARAKIN_BUILD_APPS "Build the command-line tools" ON)
option(PARAKIN_BUILD_BENCHMARKS "Build the benchmarks (needs Google Benchmark)" ON)
option(PARAKIN_INSTALL "Generate install rules and the exported package" ON)
set(PARAKIN_PYTHON AUTO CACHE STRING
    "Build the Python module (python/, docs/python.md): ON, OFF, or AUTO (when pybind11 and the Python 3 development files are found)")
set(PARAKIN_SANITIZE "" CACHE STRING
    "Sanitizers for every target built here, e.g. address,undefined (empty: none)")

if(PARAKIN_SANITIZE)
  add_compile_options(-fsanitize=${PARAKIN_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${PARAKIN_SANITIZE})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# parakin::core — header-only, Eigen only.
add_library(parakin_core INTERFACE)
add_library(parakin::core ALIAS parakin_core)
target_include_directories(parakin_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(parakin_core INTERFACE Eigen3::Eigen)
target_compile_features(parakin_core INTERFACE cxx_std_17)
set_target_properties(parakin_core PROPERTIES EXPORT_NAME core)

# Warnings for everything built here. Build-tree only: a target that links it privately
# can still be exported (the installed parakin::warnings is empty).
add_library(parakin_warnings INTERFACE)
target_compile_options(parakin_warnings INTERFACE $<BUILD_INTERFACE:-Wall -Wextra -Wpedantic>)
set_target_properties(parakin_warnings PROPERTIES EXPORT_NAME warnings)

add_subdirectory(src)
add_subdirectory(drivers)
if(PARAKIN_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(PARAKIN_PYTHON)
  add_subdirectory(python)
endif()
if(PARAKIN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(PARAKIN_BUILD_APPS)
  add_subdirectory(docs/man)
endif()
include(cmake/api_reference.cmake)
include(cmake/style.cmake)

# Last: install rules look at which targets the subdirectories defined.
if(PARAKIN_INSTALL)
  include(cmake/parakinInstall.cmake)
endif()
