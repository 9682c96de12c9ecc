# The installed package works for a downstream project (ctest `install_downstream`).
#
#   cmake -DMPM_BINARY_DIR=<build> -DMPM_SOURCE_DIR=<source> -DMPM_WORK_DIR=<scratch>
#         -P tests/downstream/run_downstream_test.cmake
#
# 1. `cmake --install <build> --prefix <scratch>/prefix`;
# 2. configure tests/downstream against that prefix only (CMAKE_PREFIX_PATH, no package
#    registry) into <scratch>/build, check that mpmplan was found *there*, build it;
# 3. run the downstream executable (FK of the thesis start configuration against ERRATA.md's
#    reference, with the embedded robot and with the installed share/mpmplan/robots/thesis.yaml);
# 4. run the installed bin/mpm: `model --json` and `fk ... --json` must print valid JSON with the
#    thesis numbers.
# Any failure is a FATAL_ERROR that shows the command's output.
cmake_minimum_required(VERSION 3.25)

foreach(var MPM_BINARY_DIR MPM_SOURCE_DIR MPM_WORK_DIR)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "run_downstream_test.cmake: -D${var}=... is required")
  endif()
endforeach()

set(prefix "${MPM_WORK_DIR}/prefix")
set(build "${MPM_WORK_DIR}/build")
file(REMOVE_RECURSE "${MPM_WORK_DIR}")
file(MAKE_DIRECTORY "${MPM_WORK_DIR}")

# Build the downstream project the way the package itself was built.
load_cache("${MPM_BINARY_DIR}" READ_WITH_PREFIX MAIN_
  CMAKE_GENERATOR CMAKE_CXX_COMPILER CMAKE_BUILD_TYPE CMAKE_MAKE_PROGRAM)
set(config_args "")
if(MAIN_CMAKE_BUILD_TYPE)
  set(config_args --config "${MAIN_CMAKE_BUILD_TYPE}")
endif()

# Runs a command; on failure stops with its output. Stores stdout in ${out_var}.
function(run_step name out_var)
  execute_process(COMMAND ${ARGN}
    WORKING_DIRECTORY "${MPM_WORK_DIR}"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "install_downstream: ${name} failed (exit ${rc})\n"
      "command: ${cmd}\n--- stdout ---\n${out}\n--- stderr ---\n${err}")
  endif()
  set(${out_var} "${out}" PARENT_SCOPE)
  message(STATUS "install_downstream: ${name}: ok")
endfunction()

# 1. Install.
run_step("install" install_out
  "${CMAKE_COMMAND}" --install "${MPM_BINARY_DIR}" --prefix "${prefix}" ${config_args})
foreach(f include/mpm/kinematics/kinematics.hpp include/mpm/io/robot_yaml.hpp
          share/mpmplan/robots/thesis.yaml)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "install_downstream: ${prefix}/${f} was not installed\n${install_out}")
  endif()
endforeach()
file(GLOB_RECURSE config_files "${prefix}/*/mpmplanConfig.cmake")
if(NOT config_files)
  message(FATAL_ERROR "install_downstream: no mpmplanConfig.cmake under ${prefix}\n${install_out}")
endif()

# 2. Configure and build the downstream project against the prefix only.
set(configure_args -S "${MPM_SOURCE_DIR}/tests/downstream" -B "${build}"
  "-DCMAKE_PREFIX_PATH=${prefix}"
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
  -DCMAKE_FIND_PACKAGE_NO_PACKAGE_REGISTRY=ON)
if(MAIN_CMAKE_GENERATOR)
  list(APPEND configure_args -G "${MAIN_CMAKE_GENERATOR}")
endif()
if(MAIN_CMAKE_MAKE_PROGRAM)
  list(APPEND configure_args "-DCMAKE_MAKE_PROGRAM=${MAIN_CMAKE_MAKE_PROGRAM}")
endif()
if(MAIN_CMAKE_CXX_COMPILER)
  list(APPEND configure_args "-DCMAKE_CXX_COMPILER=${MAIN_CMAKE_CXX_COMPILER}")
endif()
if(MAIN_CMAKE_BUILD_TYPE)
  list(APPEND configure_args "-DCMAKE_BUILD_TYPE=${MAIN_CMAKE_BUILD_TYPE}")
endif()
run_step("configure downstream" configure_out "${CMAKE_COMMAND}" ${configure_args})

# The package must come from the prefix, not from the build tree or a system copy.
load_cache("${build}" READ_WITH_PREFIX DOWN_ mpmplan_DIR)
file(REAL_PATH "${prefix}" real_prefix)
file(REAL_PATH "${DOWN_mpmplan_DIR}" real_pkg_dir)
string(FIND "${real_pkg_dir}/" "${real_prefix}/" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "install_downstream: mpmplan was found in '${DOWN_mpmplan_DIR}', "
    "not under the install prefix '${prefix}'\n${configure_out}")
endif()

run_step("build downstream" build_out "${CMAKE_COMMAND}" --build "${build}" ${config_args})

# 3. Run the downstream executable.
file(GLOB_RECURSE exe LIST_DIRECTORIES false "${build}/mpm_downstream" "${build}/mpm_downstream.exe")
list(FILTER exe EXCLUDE REGEX "/CMakeFiles/")
if(NOT exe)
  message(FATAL_ERROR "install_downstream: the downstream executable was not built\n${build_out}")
endif()
list(GET exe 0 exe)
run_step("run downstream executable" run_out "${exe}" "${prefix}/share/mpmplan/robots/thesis.yaml")
if(NOT run_out MATCHES "downstream check passed")
  message(FATAL_ERROR "install_downstream: unexpected output of ${exe}:\n${run_out}")
endif()

# 4. The installed CLI runs on its own (embedded robot) and prints one JSON object.
set(mpm_exe "${prefix}/bin/mpm")
if(NOT EXISTS "${mpm_exe}")
  message(FATAL_ERROR "install_downstream: ${mpm_exe} was not installed\n${install_out}")
endif()
run_step("installed mpm model --json" model_json "${mpm_exe}" model --json)
string(JSON q_min_2 ERROR_VARIABLE json_err GET "${model_json}" limits q_min 2)
if(json_err OR NOT q_min_2 EQUAL 0.65)
  message(FATAL_ERROR "install_downstream: `mpm model --json` printed no valid model "
    "(limits.q_min[2] = '${q_min_2}', ${json_err}):\n${model_json}")
endif()
foreach(key q_max qd_max qdd_max qddd_max tau_min tau_max)
  string(JSON n ERROR_VARIABLE json_err LENGTH "${model_json}" limits ${key})
  if(json_err OR NOT n EQUAL 5)
    message(FATAL_ERROR "install_downstream: limits.${key} is not a 5-vector:\n${model_json}")
  endif()
endforeach()
run_step("installed mpm fk --json" fk_json "${mpm_exe}" fk --joints 0 0 1.3 0.8 1.4 --json)
string(JSON px ERROR_VARIABLE json_err GET "${fk_json}" platform 0)
# ERRATA.md: x_p = -0.1176100603272921 (compared as numbers by CMake).
if(json_err OR NOT (px GREATER -0.117610060328 AND px LESS -0.117610060326))
  message(FATAL_ERROR "install_downstream: installed `mpm fk` platform[0] = '${px}' "
    "(${json_err}), expected -0.1176100603272921:\n${fk_json}")
endif()

message(STATUS "install_downstream: the installed mpmplan package works")
