# SPDX-License-Identifier: BSD-3-Clause
# core_headers_strict: parakin/parakin.hpp and the main templates for double and float,
# plus every core header on its own (each must be self-contained), compiled with -Werror
# -fno-exceptions -fno-rtti. The object library is not part of `all`: the test builds it,
# so a new warning fails ctest without blocking the rest of the build.

set(_parakin_core_dirs core geometry model kinematics screw device sim stream fault)
set(_parakin_core_headers)
foreach(dir IN LISTS _parakin_core_dirs)
  file(GLOB _h CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
       ${PROJECT_SOURCE_DIR}/include/parakin/${dir}/*.hpp)
  list(APPEND _parakin_core_headers ${_h})
endforeach()
list(SORT _parakin_core_headers)

set(_self_contained_sources)
foreach(h IN LISTS _parakin_core_headers)
  string(MAKE_C_IDENTIFIER "${h}" _id)
  set(_cpp ${CMAKE_CURRENT_BINARY_DIR}/self_contained/${_id}.cpp)
  file(CONFIGURE OUTPUT ${_cpp} CONTENT "#include \"${h}\"\n#include \"${h}\"\n")
  list(APPEND _self_contained_sources ${_cpp})
endforeach()

add_library(parakin_core_headers_strict OBJECT EXCLUDE_FROM_ALL
  core_headers_strict.cpp ${_self_contained_sources})
target_link_libraries(parakin_core_headers_strict PRIVATE parakin::core)
# -O2 whatever the build type: flow-based warnings (-Wmaybe-uninitialized, -Warray-bounds)
# need optimisation, but GCC 12 at -O3 reports a false -Warray-bounds inside libstdc++'s
# std::sort on a 4-element StaticVector (polynomial.hpp).
target_compile_options(parakin_core_headers_strict PRIVATE
  -O2 -Wall -Wextra -Wpedantic -Werror -fno-exceptions -fno-rtti)

add_test(NAME core_headers_strict
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --config $<CONFIG> --parallel 2
          --target parakin_core_headers_strict)
set_tests_properties(core_headers_strict PROPERTIES TIMEOUT 1200 COST 200)

# The umbrella header lists every header of those directories.
add_test(NAME umbrella_header_complete
  COMMAND ${CMAKE_COMMAND} -DINCLUDE_DIR=${PROJECT_SOURCE_DIR}/include
          "-DDIRS=${_parakin_core_dirs}" -P ${CMAKE_CURRENT_SOURCE_DIR}/check_umbrella.cmake)
