cmake_minimum_required(VERSION 3.25)
project(mpmplan VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)  # for clang-tidy (tests/lint)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MPM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MPM_BUILD_BENCHMARKS "Build the Google Benchmark timings" ON)
option(MPM_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
# Reliability builds (docs/reliability.md, scripts/sanitize.sh): every target of the project with
# AddressSanitizer + UndefinedBehaviorSanitizer, any finding fatal; and the libFuzzer targets of
# tests/fuzz (clang only), which link a copy of the library built with the fuzzer's coverage
# hooks (mpm_fuzz_coverage, below).
option(MPM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MPM_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(MPM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MPM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MPM_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
# Comparison solvers for the planner race (docs/planning.md); IPOPT comes through pkg-config.
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

# Warnings for every target of ours.
add_library(mpm_warnings INTERFACE)
target_compile_options(mpm_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${MPM_WARNINGS_AS_ERRORS}>:-Werror>
  # GCC 12's -Wrestrict misfires on std::string operator+ (GCC bug 105651).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

# The default robot is the shipped YAML file, embedded verbatim: one source of truth.
file(READ ${CMAKE_SOURCE_DIR}/examples/robots/thesis.yaml MPM_THESIS_ROBOT_YAML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS examples/robots/thesis.yaml)
configure_file(cmake/embedded_robot.cpp.in ${CMAKE_BINARY_DIR}/generated/embedded_robot.cpp @ONLY)

add_library(mpm
  src/model/model.cpp
  src/io/robot_yaml.cpp
  src/io/json.cpp
  src/kinematics/base.cpp
  src/kinematics/delta.cpp
  src/kinematics/mpm_kinematics.cpp
  src/kinematics/redundancy.cpp
  src/kinematics/workspace.cpp
  src/dynamics/dynamics.cpp
  src/trajectory/cycloid.cpp
  src/control/task_space.cpp
  src/control/simulation.cpp
  src/optim/problem.cpp
  src/optim/augmented_lagrangian.cpp
  src/optim/shooting.cpp
  src/optim/peers_ipopt.cpp
  src/optim/peers_nlopt.cpp
  src/planning/task.cpp
  src/planning/transcription.cpp
  src/planning/planner.cpp
  src/planning/pareto.cpp
  src/io/task_yaml.cpp
  src/io/plan_json.cpp
  src/control/tracking.cpp
  src/learning/anfis.cpp
  src/learning/nefik.cpp
  src/planning/dataset.cpp
  src/planning/online.cpp
  ${CMAKE_BINARY_DIR}/generated/embedded_robot.cpp)
add_library(mpm::mpm ALIAS mpm)
set_target_properties(mpm PROPERTIES EXPORT_NAME mpm OUTPUT_NAME mpmplan)
target_include_directories(mpm PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# errno from libm is never read: let the compiler fuse sin/cos and inline sqrt.
target_compile_options(mpm PRIVATE -fno-math-errno)
target_link_libraries(mpm PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE yaml-cpp
  NLopt::nlopt $<BUILD_INTERFACE:PkgConfig::IPOPT> $<BUILD_INTERFACE:mpm_warnings>)
# The static library's users link IPOPT through its flags (the pkg-config target is not exported).
target_link_libraries(mpm INTERFACE $<INSTALL_INTERFACE:${IPOPT_LINK_LIBRARIES}>)

# The 3D viewer (`mpm view`, docs/viewer.md): the page template viewer/* is embedded verbatim;
# three.js is read at run time from Debian's libjs-three (or $MPM_THREE_JS).
foreach(asset html css js)
  string(TOUPPER ${asset} ASSET)
  file(READ ${CMAKE_SOURCE_DIR}/viewer/viewer.${asset} MPM_VIEWER_${ASSET})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS viewer/viewer.${asset})
endforeach()
configure_file(viewer/viewer_assets.cpp.in ${CMAKE_BINARY_DIR}/generated/viewer_assets.cpp @ONLY)
find_file(MPM_THREE_JS three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH
  DOC "three.js inlined into the pages of mpm view (Debian package libjs-three)")
if(NOT MPM_THREE_JS)
  message(WARNING "three.min.js not found (apt install libjs-three): `mpm view` will fail until "
                  "it is installed or MPM_THREE_JS names it")
  set(MPM_THREE_JS_DEFAULT /usr/share/javascript/three/three.min.js)
else()
  set(MPM_THREE_JS_DEFAULT ${MPM_THREE_JS})
endif()
target_sources(mpm PRIVATE src/io/viewer.cpp ${CMAKE_BINARY_DIR}/generated/viewer_assets.cpp)
set_source_files_properties(src/io/viewer.cpp PROPERTIES
  COMPILE_DEFINITIONS "MPM_THREE_JS_DEFAULT=\"${MPM_THREE_JS_DEFAULT}\"")

if(MPM_BUILD_FUZZERS)
  # The fuzz targets' copy of the library, with libFuzzer's coverage hooks (edge counters and
  # comparison tracing) so that the fuzzer can find its way into the loaders. Only tests/fuzz
  # links it: the hooks make the solvers about 30x slower, which the test suite's planning runs
  # under the sanitizers cannot afford.
  get_target_property(mpm_sources mpm SOURCES)
  add_library(mpm_fuzz_coverage STATIC ${mpm_sources})
  target_include_directories(mpm_fuzz_coverage PUBLIC ${CMAKE_SOURCE_DIR}/include)
  target_compile_options(mpm_fuzz_coverage PRIVATE -fno-math-errno -fsanitize=fuzzer-no-link)
  target_link_libraries(mpm_fuzz_coverage PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE yaml-cpp
    NLopt::nlopt PkgConfig::IPOPT mpm_warnings)
endif()

add_executable(mpm_cli apps/mpm/main.cpp apps/mpm/cmd_nefik.cpp apps/mpm/cmd_dataset.cpp
  apps/mpm/cmd_online.cpp)
set_target_properties(mpm_cli PROPERTIES OUTPUT_NAME mpm)
target_link_libraries(mpm_cli PRIVATE mpm nlohmann_json::nlohmann_json CLI11::CLI11 mpm_warnings)

install(TARGETS mpm EXPORT mpmplanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# With BUILD_SHARED_LIBS=ON the installed mpm must find the installed libmpmplan.so.
file(RELATIVE_PATH MPM_BIN_TO_LIB /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
set_target_properties(mpm_cli PROPERTIES INSTALL_RPATH "$ORIGIN/${MPM_BIN_TO_LIB}")
install(TARGETS mpm_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/mpm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES examples/robots/thesis.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/mpmplan/robots)
install(EXPORT mpmplanTargets NAMESPACE mpm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mpmplan)
configure_package_config_file(cmake/mpmplanConfig.cmake.in
  ${CMAKE_BINARY_DIR}/mpmplanConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mpmplan)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/mpmplanConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/mpmplanConfig.cmake ${CMAKE_BINARY_DIR}/mpmplanConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mpmplan)

if(MPM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MPM_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(MPM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The Python package mpmplan (python/, docs/python.md). Required by default so that a machine
# without pybind11 fails at configure time instead of silently skipping the package and its tests.
option(MPM_BUILD_PYTHON "Build the mpmplan Python package (pybind11) and its pytest suite" ON)
if(MPM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
