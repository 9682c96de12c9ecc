#pragma once
/// How many times slower this build runs than the Release build. Tests multiply the wall-clock
/// limits they give solves (and CLI runs) by it, so that the sanitized build (CMake's MPM_SANITIZE,
/// scripts/sanitize.sh; measured about 16x slower) checks the same outcomes instead of running
/// into a limit chosen for Release timings. 1 in every other build.
#include <string>
#include <vector>

namespace mpm_test {
#ifdef MPM_TEST_SLOWDOWN
inline constexpr double kSlowdown = MPM_TEST_SLOWDOWN;
#else
inline constexpr double kSlowdown = 1;
#endif

/// A solve's time limit for this build: `release_seconds` times the slowdown.
inline double time_limit(double release_seconds) { return release_seconds * kSlowdown; }

/// `mpm plan`/`pareto` arguments with `--time-limit` scaled from the task's default (60 s);
/// unchanged in a build at full speed, so that the default invocation itself is what is tested.
inline std::vector<std::string> scaled_time_limit(std::vector<std::string> argv, double release_seconds = 60) {
  if (kSlowdown != 1) {
    argv.emplace_back("--time-limit");
    argv.push_back(std::to_string(time_limit(release_seconds)));
  }
  return argv;
}
}  // namespace mpm_test
