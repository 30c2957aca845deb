# SPDX-License-Identifier: BSD-3-Clause
# One estimation pipeline: `parakin monitor` over a counts log and hcd replaying the same log
# give the same poses, flags and isolated channels (test_same_pipeline.py).
if(NOT TARGET parakin OR NOT TARGET hcd)
  return()
endif()
parakin_add_python_tests(${CMAKE_CURRENT_SOURCE_DIR}/test_same_pipeline.py pipeline_ pipeline 300
                         $<TARGET_FILE:parakin> $<TARGET_FILE:hcd> ${PROJECT_SOURCE_DIR}/python)
