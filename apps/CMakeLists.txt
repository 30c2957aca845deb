# SPDX-License-Identifier: BSD-3-Clause
# Command-line tools.

# parakin: fdp / ik / model on JSON lines (docs/cli.md).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The numbers of both tools' command lines (apps/common/numbers.hpp).
add_library(parakin_cli_numbers STATIC common/numbers.cpp)
target_include_directories(parakin_cli_numbers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(parakin_cli_numbers PUBLIC CLI11::CLI11 PRIVATE parakin_warnings)
target_compile_definitions(parakin_cli_numbers PUBLIC PARAKIN_VERSION="${PROJECT_VERSION}")  # version.hpp

add_executable(parakin parakin/main.cpp parakin/command.cpp parakin/kinematics.cpp parakin/monitor.cpp
  parakin/screws.cpp)
target_link_libraries(parakin PRIVATE
  parakin::io parakin::analysis parakin::core parakin_cli_numbers CLI11::CLI11 nlohmann_json::nlohmann_json parakin_warnings)
add_subdirectory(hcd)
# The fake sender, for trying hcview without hcd: beside the installed package parakin
# (PREFIX/share/parakin/python, cmake/parakinInstall.cmake), whose stream module it uses.
if(PARAKIN_INSTALL AND TARGET hcd)
  include(GNUInstallDirs)
  install(PROGRAMS python/fake_hcd.py DESTINATION ${CMAKE_INSTALL_DATADIR}/parakin/python)
endif()

# parakin calibrate / simulate, where parakin::calibration (Ceres) is built.
if(TARGET parakin::calibration)
  target_sources(parakin PRIVATE parakin/calibrate.cpp parakin/report.cpp)
  target_link_libraries(parakin PRIVATE parakin::calibration)
  target_compile_definitions(parakin PRIVATE PARAKIN_HAVE_CALIBRATION)
endif()
