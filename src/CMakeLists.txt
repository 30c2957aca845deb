# SPDX-License-Identifier: BSD-3-Clause
# Compiled targets: parakin::analysis (the offline screw-theory analyses), parakin::io (model
# files), parakin::calibration (Ceres).

# parakin::analysis — the line-dependency case classifier and the Table 3.1 survey
# (include/parakin/screw/cases.hpp, survey.hpp): double code with SVDs and eigen-solvers,
# compiled here once rather than in every translation unit that includes the headers.
add_library(parakin_analysis screw/cases.cpp screw/survey.cpp)
add_library(parakin::analysis ALIAS parakin_analysis)
target_include_directories(parakin_analysis PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(parakin_analysis PUBLIC parakin::core PRIVATE parakin_warnings)
set_target_properties(parakin_analysis PROPERTIES
  EXPORT_NAME analysis
  POSITION_INDEPENDENT_CODE ON)

# parakin::io — model files (YAML, docs/model-file.md). yaml-cpp stays private: the public
# header include/parakin/io/model_file.hpp does not include it.
find_package(yaml-cpp REQUIRED)
if(TARGET yaml-cpp::yaml-cpp)
  set(PARAKIN_YAML_CPP_TARGET yaml-cpp::yaml-cpp)
else()
  set(PARAKIN_YAML_CPP_TARGET yaml-cpp)  # yaml-cpp < 0.8
endif()

add_library(parakin_io io/model_file.cpp io/model_source.cpp io/atomic_file.cpp io/counts_log.cpp
  io/yaml_document.cpp)
target_compile_definitions(parakin_io PRIVATE PARAKIN_SHIPPED_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
add_library(parakin::io ALIAS parakin_io)
target_link_libraries(parakin_io
  PUBLIC parakin::core
  PRIVATE ${PARAKIN_YAML_CPP_TARGET} parakin_warnings)
set_target_properties(parakin_io PROPERTIES
  EXPORT_NAME io
  POSITION_INDEPENDENT_CODE ON)

# parakin::calibration — kinematic calibration (Ceres, Debian libceres-dev). Only
# where Ceres is installed; the core never includes it.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  add_library(parakin_calibration calibration/calibrate.cpp)
  add_library(parakin::calibration ALIAS parakin_calibration)
  target_link_libraries(parakin_calibration
    PUBLIC parakin::core
    PRIVATE Ceres::ceres parakin_warnings)
  set_target_properties(parakin_calibration PROPERTIES
    EXPORT_NAME calibration
    POSITION_INDEPENDENT_CODE ON)
endif()
