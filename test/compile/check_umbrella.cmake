# SPDX-License-Identifier: BSD-3-Clause
# cmake -DINCLUDE_DIR=<include> -DDIRS=core;geometry;... -P check_umbrella.cmake
# Fails when a header under include/parakin/<DIRS> is not included by parakin/parakin.hpp,
# or when the umbrella includes a header that does not exist.
cmake_minimum_required(VERSION 3.25)
file(READ ${INCLUDE_DIR}/parakin/parakin.hpp umbrella)
string(REGEX MATCHALL "#include \"parakin/[^\"]+\"" lines "${umbrella}")
set(included)
foreach(l IN LISTS lines)
  string(REGEX REPLACE "#include \"(.*)\"" "\\1" h "${l}")
  list(APPEND included ${h})
endforeach()

set(missing)
foreach(dir IN LISTS DIRS)
  file(GLOB headers RELATIVE ${INCLUDE_DIR} ${INCLUDE_DIR}/parakin/${dir}/*.hpp)
  foreach(h IN LISTS headers)
    if(NOT h IN_LIST included)
      list(APPEND missing ${h})
    endif()
  endforeach()
endforeach()
set(stale)
foreach(h IN LISTS included)
  if(NOT EXISTS ${INCLUDE_DIR}/${h})
    list(APPEND stale ${h})
  endif()
endforeach()

if(missing OR stale)
  list(JOIN missing "\n  " m)
  list(JOIN stale "\n  " s)
  message(FATAL_ERROR "include/parakin/parakin.hpp is out of date.\n"
                      "Not included:\n  ${m}\nIncluded but absent:\n  ${s}")
endif()
list(LENGTH included n)
message(STATUS "parakin.hpp includes all ${n} core headers")
