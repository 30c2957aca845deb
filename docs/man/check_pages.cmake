# SPDX-License-Identifier: BSD-3-Clause
# cmake -DGROFF=<groff> -DPAGES=<page;...> -P check_pages.cmake: fails on any groff warning
# and on a page without its OPTIONS section (the tool's --help).
cmake_minimum_required(VERSION 3.25)
foreach(page IN LISTS PAGES)
  execute_process(COMMAND ${GROFF} -man -ww -z ${page} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR err)
    message(FATAL_ERROR "${page}: groff: ${err}")
  endif()
  file(READ ${page} text)
  if(NOT text MATCHES "\n\\.SH OPTIONS\n\\.nf\n[^.]")
    message(FATAL_ERROR "${page}: no OPTIONS section with the tool's --help")
  endif()
endforeach()
list(LENGTH PAGES n)
message(STATUS "${n} man pages render without warnings")
