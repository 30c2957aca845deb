# SPDX-License-Identifier: BSD-3-Clause
# The packaging test (see CMakeLists.txt). Arguments: BUILD_DIR, WORK_DIR, CONSUMER_DIR,
# CONFIG, GENERATOR, CXX_COMPILER, EXPECT_VERSION, SANITIZE (the build's sanitizers: a
# sanitized static parakin::io needs a sanitized consumer), EXAMPLES_DIR (examples/, built
# and run against the installed package too), PYTHON (where the compiled Python module is
# built: the interpreter it is for).
cmake_minimum_required(VERSION 3.25)
set(stage ${WORK_DIR}/stage)
set(consumer_build ${WORK_DIR}/consumer-build)
file(REMOVE_RECURSE ${stage} ${consumer_build})

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT rc EQUAL 0)
    list(JOIN ARGN " " cmd)
    message(FATAL_ERROR "packaging: command failed (${rc}): ${cmd}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

if(NOT CONFIG)
  set(CONFIG Release)
endif()

message(STATUS "packaging: installing ${BUILD_DIR} into ${stage}")
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${stage} --config ${CONFIG})
set(python_dir ${stage}/share/parakin/python)
foreach(f include/parakin/parakin.hpp include/parakin/kinematics/forward.hpp
    share/parakin/models/rsi-thesis-complete.yaml share/parakin/python/parakin/__init__.py
    share/parakin/python/parakin/stream.py share/parakin/python/parakin/py.typed)
  if(NOT EXISTS ${stage}/${f})
    message(FATAL_ERROR "packaging: ${f} was not installed")
  endif()
endforeach()
if(PYTHON)
  # The installed package with its compiled module beside the pure-Python parts.
  run(${CMAKE_COMMAND} -E env PYTHONPATH=${python_dir} ${PYTHON} -c
      "import parakin, parakin.stream\nprint('parakin', parakin.__version__, parakin._parakin.__file__)")
  string(FIND "${run_output}" "parakin ${EXPECT_VERSION} ${python_dir}/parakin/_parakin" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "packaging: the installed package parakin does not import its compiled module: ${run_output}")
  endif()
endif()
if(EXISTS ${BUILD_DIR}/apps/hcd/hcd)
  foreach(f bin/hcd bin/hcdctl bin/hcview share/parakin/hcd.service
      share/parakin/python/fake_hcd.py share/man/man1/parakin.1 share/man/man8/hcd.8
      share/man/man1/hcdctl.1)
    if(NOT EXISTS ${stage}/${f})
      message(FATAL_ERROR "packaging: ${f} was not installed")
    endif()
  endforeach()
  # The installed hcview finds the installed package parakin (its stream module) and
  # receives from the installed fake sender, on a port of this build tree's own (builds test
  # side by side).
  run(${stage}/bin/hcview --help)
  string(MD5 port_hash "${WORK_DIR}")
  string(SUBSTRING "${port_hash}" 0 3 port_hash)
  math(EXPR port "20000 + 0x${port_hash}")
  execute_process(
    COMMAND ${python_dir}/fake_hcd.py --dest 127.0.0.1:${port} --rate 200 --duration 3
    COMMAND ${stage}/bin/hcview --listen 127.0.0.1:${port} --plain --duration 3
    OUTPUT_VARIABLE out ERROR_VARIABLE err RESULTS_VARIABLE rcs)
  if(NOT rcs STREQUAL "0;0" OR NOT out MATCHES "hcview: summary: [1-9][0-9]* packets")
    message(FATAL_ERROR "packaging: installed hcview receiving from fake_hcd (${rcs}): ${out}${err}")
  endif()
endif()
file(GLOB_RECURSE config_files ${stage}/*/parakinConfig.cmake)
if(NOT config_files)
  message(FATAL_ERROR "packaging: no parakinConfig.cmake under ${stage}")
endif()

set(sanitize_flags)
if(SANITIZE)
  set(sanitize_flags "-DCMAKE_CXX_FLAGS=-fsanitize=${SANITIZE}"
                     "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${SANITIZE}")
endif()

# Only the staging prefix: no package registry, no system copy of parakin.
run(${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${consumer_build} -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=${CONFIG}
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
    -DCMAKE_PREFIX_PATH=${stage}
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
    -DPARAKIN_STAGE=${stage}
    -DPARAKIN_EXPECT_VERSION=${EXPECT_VERSION}
    ${sanitize_flags})
run(${CMAKE_COMMAND} --build ${consumer_build} --config ${CONFIG})

find_program(consumer_exe parakin_consumer PATHS ${consumer_build} ${consumer_build}/${CONFIG}
             NO_DEFAULT_PATH REQUIRED)
run(${consumer_exe})

# The example manipulator at the pose of Tables 2.6/2.7 (hand-controller.md section 1).
foreach(expect
    "p1 0.962866 1.295648 0.596515"
    "p2 -0.966252 -0.415850 0.281430"
    "p3 1.503385 -1.179798 0.022055"
    "rpy -0.300000 0.100000 0.200000"
    "position 0.500000 -0.100000 0.300000"
    "parakin consumer: ok")
  string(FIND "${run_output}" "${expect}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "packaging: consumer output lacks '${expect}'")
  endif()
endforeach()
# parakin::io, when it was installed.
find_program(consumer_io_exe parakin_consumer_io PATHS ${consumer_build} ${consumer_build}/${CONFIG}
             NO_DEFAULT_PATH)
if(EXISTS ${stage}/include/parakin/io)
  if(NOT consumer_io_exe)
    message(FATAL_ERROR "packaging: parakin::io is installed but the consumer did not build against it")
  endif()
  run(${consumer_io_exe})
  string(FIND "${run_output}" "parakin consumer io: ok" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "packaging: io consumer output lacks 'parakin consumer io: ok'")
  endif()
endif()
# The examples a user copies, against the installed package only.
set(examples_build ${WORK_DIR}/examples-build)
file(REMOVE_RECURSE ${examples_build})
run(${CMAKE_COMMAND} -S ${EXAMPLES_DIR} -B ${examples_build} -G ${GENERATOR} -DCMAKE_BUILD_TYPE=${CONFIG}
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_PREFIX_PATH=${stage} -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
    ${sanitize_flags})
run(${CMAKE_COMMAND} --build ${examples_build} --config ${CONFIG})
run(${examples_build}/assembly_modes)
if(NOT run_output MATCHES "3-2-1: ok, 4 modes" OR NOT run_output MATCHES "rpy  -0.300   0.100   0.200  p   0.500  -0.100   0.300 in")
  message(FATAL_ERROR "packaging: examples/assembly_modes does not print the test vector's four modes")
endif()
if(EXISTS ${stage}/include/parakin/calibration)
  run(${examples_build}/calibrate_simulated)
  if(NOT run_output MATCHES "converged yes" OR NOT run_output MATCHES "AB distance error: .* after")
    message(FATAL_ERROR "packaging: examples/calibrate_simulated did not converge: ${run_output}")
  endif()
endif()
if(EXISTS ${stage}/bin/hcd AND EXISTS ${examples_build}/estimate_counts_log)
  # A counts log of the installed daemon's simulated device, through the estimator example.
  run(${stage}/bin/hcd --backend sim --duration 0.3 --realtime false --warm-up false --control-socket none
      --dest 127.0.0.1:9 --record ${examples_build}/sim.pkrc)
  run(${stage}/bin/hcd --export-csv ${examples_build}/sim.pkrc ${examples_build}/sim.csv)
  # The installed tools find the installed model files by name.
  run(${stage}/bin/parakin model --model rsi-thesis-complete)
  if(NOT run_output MATCHES "name: ")
    message(FATAL_ERROR "packaging: the installed parakin does not find rsi-thesis-complete: ${run_output}")
  endif()
  execute_process(COMMAND ${examples_build}/estimate_counts_log INPUT_FILE ${examples_build}/sim.csv
                  OUTPUT_VARIABLE out RESULT_VARIABLE rc)
  string(REGEX MATCHALL "\n[0-9]+ flags 0x0001 isolated  -1  p " posed "\n${out}")
  list(LENGTH posed n)
  if(NOT rc EQUAL 0 OR n LESS 250)
    message(FATAL_ERROR "packaging: examples/estimate_counts_log posed ${n} of 300 rows (${rc}): ${out}")
  endif()
  # The C++ and Python stream receivers, each receiving from the installed fake sender.
  math(EXPR receiver_port "${port} + 1")
  foreach(receiver "${examples_build}/stream_receiver" "python3;${EXAMPLES_DIR}/stream_receiver.py")
    execute_process(
      COMMAND ${python_dir}/fake_hcd.py --dest 127.0.0.1:${receiver_port} --rate 200 --duration 2
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${python_dir} ${receiver} ${receiver_port} 1.5
      OUTPUT_VARIABLE out ERROR_VARIABLE err RESULTS_VARIABLE rcs)
    if(NOT rcs STREQUAL "0;0" OR NOT out MATCHES "received [1-9][0-9]* lost 0")
      message(FATAL_ERROR "packaging: ${receiver} receiving from fake_hcd (${rcs}): ${out}${err}")
    endif()
  endforeach()
endif()
message(STATUS "packaging: ok")
