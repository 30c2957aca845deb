# SPDX-License-Identifier: BSD-3-Clause
# Man pages of the tools: each page's template here plus the tool's own --help
# (cmake/man_page.cmake), built with the tools and installed beside them.
include(GNUInstallDirs)
set(_pages)
foreach(page parakin.1 hcd.8 hcdctl.1)
  string(REGEX REPLACE "\\.[0-9]$" "" tool ${page})
  string(REGEX REPLACE "^.*\\." "" section ${page})
  if(NOT TARGET ${tool})
    continue()
  endif()
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${page})
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:${tool}> -DTEMPLATE=${CMAKE_CURRENT_SOURCE_DIR}/${page}.in
            -DOUT=${out} -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
    DEPENDS ${tool} ${page}.in ${PROJECT_SOURCE_DIR}/cmake/man_page.cmake
    COMMENT "Man page ${page}")
  list(APPEND _pages ${out})
  if(PARAKIN_INSTALL)
    install(FILES ${out} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
  endif()
endforeach()
add_custom_target(man_pages ALL DEPENDS ${_pages})

# Each page renders without a warning from groff (man macros, all warnings on).
find_program(GROFF groff)
if(PARAKIN_BUILD_TESTS AND GROFF AND _pages)
  add_test(NAME man_pages
    COMMAND ${CMAKE_COMMAND} -DGROFF=${GROFF} "-DPAGES=${_pages}" -P ${CMAKE_CURRENT_SOURCE_DIR}/check_pages.cmake)
endif()
