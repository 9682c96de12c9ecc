find_package(benchmark REQUIRED)
add_executable(bench_kinematics timings-kinematics.cpp)
target_link_libraries(bench_kinematics PRIVATE mpm benchmark::benchmark mpm_warnings)
