# libFuzzer targets (clang only; added by the top level with -DMPM_BUILD_FUZZERS=ON, which also
# links them to mpm_fuzz_coverage, the library built with -fsanitize=fuzzer-no-link). One target per entry point that reads user
# input; each accepts its input or rejects it with mpm::InputError naming it, anything else is a
# crash (fuzz_common.hpp). scripts/fuzz.sh runs them for a bounded time.
#
#   fuzz_robot_yaml    mpm::model_from_yaml (robot files)
#   fuzz_task_yaml     mpm::task_from_yaml + planning::validate_task (task files; no planning)
#   fuzz_result_json   mpm::read_plan_result_file + validate_plan_for_tracking + viewer_scene_json
#   fuzz_anfis_model   learning::load_anfis, learning::load_nefik, planning::load_online_model
#   fuzz_cli_args      apps/mpm/main.cpp's parser and argument checks (heavy commands never run)
#
# For each, the ctest test fuzz_regress_<target> runs the binary once over every file of
# corpus/<target>/ (the seeds) and regressions/<target>/ (inputs that once crashed), without
# fuzzing (-runs=0): a regression fails the test.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
# The top level enables testing only with MPM_BUILD_TESTS; the regression tests need it too.
enable_testing()

set(MPM_FUZZ_TARGETS fuzz_robot_yaml fuzz_task_yaml fuzz_result_json fuzz_anfis_model fuzz_cli_args)
foreach(target ${MPM_FUZZ_TARGETS})
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE mpm_fuzz_coverage mpm_warnings)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  set(dirs)
  foreach(kind corpus regressions)
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/${target})
      list(APPEND dirs ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/${target})
    endif()
  endforeach()
  add_test(NAME fuzz_regress_${target} COMMAND ${target} -runs=0 -timeout=10 -rss_limit_mb=2048 ${dirs})
  set_tests_properties(fuzz_regress_${target} PROPERTIES TIMEOUT 300
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endforeach()

# The CLI: main.cpp and its subcommand files compiled into the fuzzer, main renamed (these source
# properties are local to this folder, so the mpm executable is unaffected).
set(MPM_CLI_SOURCES ${CMAKE_SOURCE_DIR}/apps/mpm/main.cpp ${CMAKE_SOURCE_DIR}/apps/mpm/cmd_nefik.cpp
  ${CMAKE_SOURCE_DIR}/apps/mpm/cmd_dataset.cpp ${CMAKE_SOURCE_DIR}/apps/mpm/cmd_online.cpp)
target_sources(fuzz_cli_args PRIVATE ${MPM_CLI_SOURCES})
set_source_files_properties(${CMAKE_SOURCE_DIR}/apps/mpm/main.cpp PROPERTIES COMPILE_DEFINITIONS main=mpm_cli_main)
target_include_directories(fuzz_cli_args PRIVATE ${CMAKE_SOURCE_DIR}/apps/mpm)
target_link_libraries(fuzz_cli_args PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11)
