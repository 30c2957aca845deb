# SPDX-License-Identifier: BSD-3-Clause
# A/D backends: implementations of parakin::device::Source (include/parakin/device/source.hpp),
# one directory each, each its own library target parakin_driver_<name> (alias
# parakin::driver_<name>).
foreach(backend sim replay socketcan canopen)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${backend}/CMakeLists.txt)
    add_subdirectory(${backend})
  endif()
endforeach()
