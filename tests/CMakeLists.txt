find_package(GTest REQUIRED)
include(GoogleTest)

# The sanitized build runs about 16x slower (docs/reliability.md): the tests scale the time limits
# they give solves by MPM_TEST_SLOWDOWN (tests/test_budget.hpp), and ctest's per-test timeout,
# which catches a hang, is longer there.
if(MPM_SANITIZE)
  set(MPM_TEST_SLOWDOWN 20)
  set(MPM_TEST_TIMEOUT 1800)
else()
  set(MPM_TEST_SLOWDOWN 1)
  set(MPM_TEST_TIMEOUT 600)
endif()

# One executable per test_*.cpp file; each registers its tests with ctest.
file(GLOB MPM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${MPM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mpm GTest::gtest GTest::gtest_main mpm_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MPM_CLI_PATH="$<TARGET_FILE:mpm_cli>"
    MPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    MPM_TEST_SLOWDOWN=${MPM_TEST_SLOWDOWN})
  add_dependencies(${name} mpm_cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${MPM_TEST_TIMEOUT})
endforeach()

# The installed package works for a downstream project: install into a scratch prefix, then
# configure, build and run tests/downstream against it. Not in the sanitizer build: the downstream
# project would have to link the sanitizer runtimes too, and it tests packaging, not memory.
if(NOT MPM_SANITIZE)
add_test(NAME install_downstream
  COMMAND ${CMAKE_COMMAND}
    -DMPM_BINARY_DIR=${CMAKE_BINARY_DIR}
    -DMPM_SOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DMPM_WORK_DIR=${CMAKE_BINARY_DIR}/downstream-test
    -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run_downstream_test.cmake)
set_tests_properties(install_downstream PROPERTIES TIMEOUT 900)
endif()

# The viewer page in headless Chromium (Debian's chromium): no JS errors, a non-blank screenshot,
# the platform shown at #t=... equal to the trajectory's (tests/viewer/check_viewer_page.py).
find_program(MPM_CHROMIUM chromium PATHS /usr/bin)
if(NOT MPM_CHROMIUM)
  set(MPM_CHROMIUM /usr/bin/chromium)  # the test then fails saying Chromium is missing
endif()
add_test(NAME viewer_page
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/viewer/check_viewer_page.py
    --mpm $<TARGET_FILE:mpm_cli> --chromium ${MPM_CHROMIUM})
set_tests_properties(viewer_page PROPERTIES TIMEOUT 300)

# docs/tutorial.md, followed as a new user would: every sh and python block in order, in a scratch
# folder laid out like the checkout with `build` linked to this build (tests/tutorial/run_tutorial.py).
# Needs the Python package (MPM_BUILD_PYTHON, defined after this folder is read: unset means ON).
if(NOT DEFINED MPM_BUILD_PYTHON OR MPM_BUILD_PYTHON)
  add_test(NAME tutorial
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tutorial/run_tutorial.py
      --source ${CMAKE_SOURCE_DIR} --build ${CMAKE_BINARY_DIR})
  set_tests_properties(tutorial PROPERTIES TIMEOUT 300 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()

# The ANFIS test loads the FLL export in fuzzylite (Debian's libfuzzylite-dev) and compares.
if(TARGET test_anfis)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)
  target_link_libraries(test_anfis PRIVATE PkgConfig::FUZZYLITE)
endif()

# Lint (issue 9): the checked-in .clang-format and .clang-tidy hold for every first-party file
# (tests/lint/). Not in the sanitizer build: the code is the same there.
if(NOT MPM_SANITIZE)
  add_test(NAME clang_format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lint/check_format.sh ${CMAKE_SOURCE_DIR})
  add_test(NAME clang_tidy
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/lint/run_clang_tidy.sh ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} 2)
  set_tests_properties(clang_tidy PROPERTIES TIMEOUT 1800 PROCESSORS 2)
endif()
