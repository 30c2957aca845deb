cmake_minimum_required(VERSION 3.25)
project(parakin VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(PARAKIN_BUILD_TESTS "Build the tests" ON)
option(PARAKIN_BUILD_APPS "Build the command-line tools" ON)
option(PARAKIN_BUILD_BENCHMARKS "Build the benchmarks" ON)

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

# Warnings for everything built here.
add_library(parakin_warnings INTERFACE)
target_compile_options(parakin_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_subdirectory(src)
if(PARAKIN_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(PARAKIN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
