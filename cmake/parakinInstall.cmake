# SPDX-License-Identifier: BSD-3-Clause
# Install rules and the exported CMake package `parakin` (namespace parakin::).
#
#   find_package(parakin 0.1 CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE parakin::core)      # Eigen only
#   target_link_libraries(app PRIVATE parakin::analysis)  # line-dependency cases, the survey
#   target_link_libraries(app PRIVATE parakin::io)        # model files (yaml-cpp), if built
#   target_link_libraries(app PRIVATE parakin::calibration)  # Ceres, if built
#   target_link_libraries(app PRIVATE parakin::driver_sim)   # also driver_replay, driver_socketcan
#
# The optional components and the tools are installed only when their targets exist.

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(PARAKIN_CMAKE_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/parakin")

# parakin::warnings is in the set only because compiled targets may link it privately;
# it carries no options outside the build tree.
set(_parakin_export_targets parakin_core parakin_analysis parakin_warnings)
# The optional components, each exported as parakin::<name> when its target was built
# (its dependency found): parakin_HAS_<NAME> tells a consumer which are there.
set(_parakin_optional io calibration driver_sim driver_replay driver_socketcan)
foreach(c IN LISTS _parakin_optional)
  string(TOUPPER ${c} C)
  set(PARAKIN_HAS_${C} OFF)
  if(TARGET parakin_${c})
    set(PARAKIN_HAS_${C} ON)
    list(APPEND _parakin_export_targets parakin_${c})
    set_target_properties(parakin_${c} PROPERTIES EXPORT_NAME ${c})
  endif()
endforeach()

install(TARGETS ${_parakin_export_targets}
  EXPORT parakinTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# Public headers. io/ and calibration/ go only with the library that implements them; each
# driver's headers with the driver.
set(_parakin_header_excludes)
if(NOT PARAKIN_HAS_IO)
  list(APPEND _parakin_header_excludes PATTERN io EXCLUDE)
endif()
if(NOT PARAKIN_HAS_CALIBRATION)
  list(APPEND _parakin_header_excludes PATTERN calibration EXCLUDE)
endif()
install(DIRECTORY include/parakin DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h" ${_parakin_header_excludes})
foreach(d SIM REPLAY SOCKETCAN)
  string(TOLOWER ${d} dir)
  if(PARAKIN_HAS_DRIVER_${d})
    install(DIRECTORY drivers/${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
endforeach()

if(TARGET parakin)
  get_target_property(_parakin_app_type parakin TYPE)
  if(_parakin_app_type STREQUAL "EXECUTABLE")
    install(TARGETS parakin RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()

# The model files of models/ (the thesis's identified devices among them).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/parakin/models
        FILES_MATCHING PATTERN "*.yaml")

# The pure-Python parts of the package parakin (python/parakin: parakin.stream, which the
# installed hcview imports, and parakin.plot), whether or not the compiled module is built;
# python/CMakeLists.txt installs that one, parakin._parakin, beside them.
# PYTHONPATH=PREFIX/share/parakin/python imports the package.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/python/parakin DESTINATION ${CMAKE_INSTALL_DATADIR}/parakin/python
        FILES_MATCHING PATTERN "*.py" PATTERN "*.pyi" PATTERN "py.typed" PATTERN "__pycache__" EXCLUDE)

install(EXPORT parakinTargets
  NAMESPACE parakin::
  FILE parakinTargets.cmake
  DESTINATION ${PARAKIN_CMAKE_DIR})

configure_package_config_file(
  ${CMAKE_CURRENT_LIST_DIR}/parakinConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/parakinConfig.cmake
  INSTALL_DESTINATION ${PARAKIN_CMAKE_DIR})
# 0.x: a minor release may break the API.
write_basic_package_version_file(
  ${CMAKE_CURRENT_BINARY_DIR}/parakinConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${CMAKE_CURRENT_BINARY_DIR}/parakinConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/parakinConfigVersion.cmake
  DESTINATION ${PARAKIN_CMAKE_DIR})
