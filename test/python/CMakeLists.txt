# SPDX-License-Identifier: BSD-3-Clause
# The Python package (docs/python.md): pytest suites, one ctest per file (python_<name>),
# the example script, and `pip install .` into a fresh venv (python_pip_install, label
# pip: slow, it builds the wheel). Run with the interpreter the module was built for.
if(NOT TARGET parakin_python)
  message(STATUS "parakin: the Python module is not built, test/python skipped")
  return()
endif()
set(env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "MPLBACKEND=Agg")
if(TARGET parakin)
  list(APPEND env "PARAKIN_CLI=$<TARGET_FILE:parakin>")  # test_fdp compares with `parakin fdp`
endif()
foreach(name models fdp screws estimation plot)
  add_test(NAME python_${name}
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_pytest.py ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(python_${name} PROPERTIES LABELS python TIMEOUT 600 SKIP_RETURN_CODE 77 ENVIRONMENT "${env}")
endforeach()
add_test(NAME python_example
         COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/assembly_modes.py
                 ${CMAKE_CURRENT_BINARY_DIR}/assembly_modes.png)
set_tests_properties(python_example PROPERTIES LABELS python TIMEOUT 300 ENVIRONMENT "${env}")
add_test(NAME python_pip_install
         COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/pip_install.py ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(python_pip_install PROPERTIES LABELS "python;pip" TIMEOUT 3600 SKIP_RETURN_CODE 77 COST 300)
