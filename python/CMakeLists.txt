# SPDX-License-Identifier: BSD-3-Clause
# The Python package parakin (docs/python.md): the compiled module parakin._parakin
# (pybind11, src/) beside the pure-Python parts (parakin/). In the build tree both land in
# build/python/parakin, so PYTHONPATH=build/python imports the package; `pip install .`
# (pyproject.toml, scikit-build-core) builds the same target into a wheel.
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT (Python_FOUND AND pybind11_FOUND))
  if(PARAKIN_PYTHON STREQUAL "AUTO")
    message(STATUS "parakin: Python development files or pybind11 not found, the Python module is not built")
    return()
  endif()
  message(FATAL_ERROR "PARAKIN_PYTHON=${PARAKIN_PYTHON} needs Python 3 (development files) and pybind11 "
                      "(Debian: python3-dev pybind11-dev)")
endif()

set(PARAKIN_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/parakin)
pybind11_add_module(parakin_python MODULE NO_EXTRAS
  src/module.cpp src/models.cpp src/kinematics.cpp src/screws.cpp src/estimation.cpp src/calibration.cpp)
set_target_properties(parakin_python PROPERTIES
  OUTPUT_NAME _parakin
  LIBRARY_OUTPUT_DIRECTORY ${PARAKIN_PYTHON_PACKAGE_DIR})
target_compile_definitions(parakin_python PRIVATE PARAKIN_VERSION="${PROJECT_VERSION}")
target_link_libraries(parakin_python PRIVATE parakin::io parakin::driver_replay parakin::driver_sim parakin_warnings)
if(TARGET parakin::calibration)
  target_link_libraries(parakin_python PRIVATE parakin::calibration)
  target_compile_definitions(parakin_python PRIVATE PARAKIN_HAVE_CALIBRATION=1)
endif()

# The pure-Python parts beside the module in the build tree.
file(GLOB PARAKIN_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/parakin/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/parakin/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/parakin/py.typed)
add_custom_target(parakin_python_files
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PARAKIN_PYTHON_PACKAGE_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${PARAKIN_PYTHON_FILES} ${PARAKIN_PYTHON_PACKAGE_DIR}
  DEPENDS ${PARAKIN_PYTHON_FILES}
  COMMENT "parakin: Python package files into ${PARAKIN_PYTHON_PACKAGE_DIR}")
add_dependencies(parakin_python parakin_python_files)

if(SKBUILD)
  # pip install .: the wheel's parakin/ holds the module; pyproject.toml adds the .py files.
  install(TARGETS parakin_python LIBRARY DESTINATION parakin)
elseif(PARAKIN_INSTALL)
  # cmake --install: beside the pure-Python package (cmake/parakinInstall.cmake installs it).
  include(GNUInstallDirs)
  install(TARGETS parakin_python LIBRARY DESTINATION ${CMAKE_INSTALL_DATADIR}/parakin/python/parakin)
endif()
