find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test_*.cpp file; each registers its tests with ctest.
file(GLOB MPM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${MPM_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mpm GTest::gtest GTest::gtest_main mpm_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MPM_CLI_PATH="$<TARGET_FILE:mpm_cli>"
    MPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(${name} mpm_cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The installed package works for a downstream project: install into a scratch prefix, then
# configure, build and run tests/downstream against it.
add_test(NAME install_downstream
  COMMAND ${CMAKE_COMMAND}
    -DMPM_BINARY_DIR=${CMAKE_BINARY_DIR}
    -DMPM_SOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DMPM_WORK_DIR=${CMAKE_BINARY_DIR}/downstream-test
    -P ${CMAKE_CURRENT_SOURCE_DIR}/downstream/run_downstream_test.cmake)
set_tests_properties(install_downstream PROPERTIES TIMEOUT 900)
