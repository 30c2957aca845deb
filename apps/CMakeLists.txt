# Command-line tools.

# parakin: fdp / ik / model on JSON lines (docs/cli.md).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(parakin parakin/main.cpp parakin/command.cpp parakin/kinematics.cpp parakin/monitor.cpp
  parakin/screws.cpp)
target_link_libraries(parakin PRIVATE
  parakin::io parakin::analysis parakin::core CLI11::CLI11 nlohmann_json::nlohmann_json parakin_warnings)
target_compile_definitions(parakin PRIVATE PARAKIN_VERSION="${PROJECT_VERSION}")
add_subdirectory(hcd)

# parakin calibrate / simulate, where parakin::calibration (Ceres) is built.
if(TARGET parakin::calibration)
  target_sources(parakin PRIVATE parakin/calibrate.cpp parakin/report.cpp)
  target_link_libraries(parakin PRIVATE parakin::calibration)
  target_compile_definitions(parakin PRIVATE PARAKIN_HAVE_CALIBRATION)
endif()
