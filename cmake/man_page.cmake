# SPDX-License-Identifier: BSD-3-Clause
# A man page from its template and the tool's own --help, so the two never disagree:
#   cmake -DTOOL=<exe> -DTEMPLATE=<page.in> -DOUT=<page> -DVERSION=<x.y.z> -P man_page.cmake
# @HELP@ in the template becomes an OPTIONS section with `TOOL --help` verbatim and, when
# that help lists "Subcommands:", a COMMANDS section with each one's --help.
cmake_minimum_required(VERSION 3.25)

function(help_of out)
  execute_process(COMMAND ${TOOL} ${ARGN} --help RESULT_VARIABLE rc OUTPUT_VARIABLE text ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "man_page: ${TOOL} ${ARGN} --help failed (${rc}): ${err}")
  endif()
  set(${out} "${text}" PARENT_SCOPE)
endfunction()

# Text shown as is: roff's escape and control characters quoted, in a no-fill block.
function(verbatim text out)
  string(REPLACE "\\" "\\e" text "${text}")
  string(REGEX REPLACE "(^|\n)([.'])" "\\1\\\\&\\2" text "${text}")
  string(REGEX REPLACE "\n+$" "" text "${text}")
  set(${out} ".nf\n${text}\n.fi\n" PARENT_SCOPE)
endfunction()

help_of(top)
verbatim("${top}" block)
set(HELP ".SH OPTIONS\n${block}")
string(FIND "${top}" "Subcommands:\n" at)
if(NOT at EQUAL -1)
  string(SUBSTRING "${top}" ${at} -1 listing)
  string(REGEX MATCHALL "\n  [a-z][a-z0-9-]*  " names "${listing}")
  string(APPEND HELP ".SH COMMANDS\n")
  foreach(n IN LISTS names)
    string(STRIP "${n}" n)
    help_of(sub ${n})
    verbatim("${sub}" block)
    string(APPEND HELP ".SS ${n}\n${block}")
  endforeach()
endif()
configure_file(${TEMPLATE} ${OUT} @ONLY)
