find_package(benchmark REQUIRED)
foreach(name kinematics dynamics learning dataset online)
  add_executable(bench_${name} timings-${name}.cpp)
  target_link_libraries(bench_${name} PRIVATE mpm benchmark::benchmark mpm_warnings)
  # Shipped models (examples/models) are found relative to the source tree.
  target_compile_definitions(bench_${name} PRIVATE MPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()

# Solver race of the planner (not Google Benchmark: whole solves of seconds, one JSON report).
add_executable(mpm-bench-planner planner.cpp)
target_link_libraries(mpm-bench-planner PRIVATE mpm nlohmann_json::nlohmann_json CLI11::CLI11 mpm_warnings)
