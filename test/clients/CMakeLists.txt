# Python stream client, fake sender and hcview: test_clients.py (python3 standard library;
# the plot tests skip when hcview's interpreter lacks matplotlib), one ctest entry per test
# (clients_<Class>.<test>, e.g. clients_Codec.test_pose_vector_encodes_to_the_hex), listed
# at configure time. Needs no compiled target.
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  message(STATUS "parakin: python3 not found, test/clients skipped")
  return()
endif()

set(_clients_script ${CMAKE_CURRENT_SOURCE_DIR}/test_clients.py)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_clients_script})
execute_process(COMMAND ${Python3_EXECUTABLE} ${_clients_script} --list
                OUTPUT_VARIABLE _clients_tests RESULT_VARIABLE _clients_rc)
if(NOT _clients_rc EQUAL 0)
  message(FATAL_ERROR "test/clients: ${_clients_script} --list failed")
endif()
string(STRIP "${_clients_tests}" _clients_tests)
string(REPLACE "\n" ";" _clients_tests "${_clients_tests}")
foreach(t IN LISTS _clients_tests)
  add_test(NAME clients_${t} COMMAND ${Python3_EXECUTABLE} ${_clients_script} ${t})
  set_tests_properties(clients_${t} PROPERTIES TIMEOUT 120 LABELS clients)
endforeach()
