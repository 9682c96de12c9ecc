#pragma once
// Runs the real `mpm` binary (MPM_CLI_PATH) as a process with stdout and stderr captured
// separately, and checks the CLI contract of SPEC §7. Shared by the CLI test suites.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace mpm_test {

namespace fs = std::filesystem;
using nlohmann::json;

struct CliRun {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline fs::path scratch_dir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("mpm-test-cli-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// Removes the scratch folder after the last test.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch_dir(), ec);
  }
};
inline ::testing::Environment* const kScratchCleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

inline fs::path fresh_path(const std::string& stem) {
  static std::atomic<int> counter{0};
  return scratch_dir() / (stem + "-" + std::to_string(counter++));
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs the mpm binary with `args`; stdout and stderr go to separate files.
inline CliRun run_mpm(const std::vector<std::string>& args) {
  const fs::path out_path = fresh_path("stdout");
  const fs::path err_path = fresh_path("stderr");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  std::vector<std::string> storage{MPM_CLI_PATH};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(storage.size() + 1);
  for (auto& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  CliRun r;
  const int rc = posix_spawn(&pid, MPM_CLI_PATH, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    ADD_FAILURE() << "posix_spawn(" << MPM_CLI_PATH << ") failed: " << rc;
    return r;
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) {
    ADD_FAILURE() << "waitpid failed";
    return r;
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  fs::remove(out_path);
  fs::remove(err_path);
  return r;
}

inline std::string describe(const std::vector<std::string>& args, const CliRun& r) {
  std::string cmd = "mpm";
  for (const auto& a : args) cmd += " " + a;
  return cmd + "\n  exit " + std::to_string(r.exit_code) + "\n  stdout: " + r.out.substr(0, 2000) +
         "\n  stderr: " + r.err.substr(0, 2000);
}

// Runs a command that must succeed with exactly one JSON object on stdout.
inline json run_json(const std::vector<std::string>& args) {
  const CliRun r = run_mpm(args);
  EXPECT_EQ(r.exit_code, 0) << describe(args, r);
  json j;
  try {
    j = json::parse(r.out);  // strict: any second value or trailing text is a parse error
  } catch (const json::exception& e) {
    ADD_FAILURE() << "stdout is not exactly one JSON value: " << e.what() << "\n" << describe(args, r);
    return json::object();
  }
  EXPECT_TRUE(j.is_object()) << describe(args, r);
  return j;
}

// A bad input: non-zero exit, stderr names it, nothing (in particular no JSON) on stdout.
inline void expect_failure(const std::vector<std::string>& args, const std::vector<std::string>& names) {
  const CliRun r = run_mpm(args);
  const std::string d = describe(args, r);
  EXPECT_NE(r.exit_code, 0) << d;
  EXPECT_FALSE(r.err.empty()) << d;
  EXPECT_EQ(r.out.find_first_not_of(" \t\r\n"), std::string::npos) << "stdout not empty: " << d;
  EXPECT_EQ(r.out.find('{'), std::string::npos) << d;
  for (const auto& n : names) EXPECT_NE(r.err.find(n), std::string::npos) << "stderr lacks '" << n << "': " << d;
}

inline std::vector<double> vec(const json& a) {
  std::vector<double> v;
  if (!a.is_array()) {
    ADD_FAILURE() << "not an array: " << a.dump();
    return v;
  }
  for (const auto& x : a) {
    if (!x.is_number()) {
      ADD_FAILURE() << "not a number: " << x.dump();
      v.push_back(NAN);
    } else {
      v.push_back(x.get<double>());
    }
  }
  return v;
}

inline Eigen::MatrixXd mat(const json& a, int rows, int cols) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Constant(rows, cols, NAN);
  EXPECT_TRUE(a.is_array() && static_cast<int>(a.size()) == rows) << a.dump();
  if (!a.is_array() || static_cast<int>(a.size()) != rows) return m;
  for (int i = 0; i < rows; ++i) {
    const auto row = vec(a[i]);
    EXPECT_EQ(static_cast<int>(row.size()), cols) << "row " << i << ": " << a[i].dump();
    for (int k = 0; k < cols && k < static_cast<int>(row.size()); ++k) m(i, k) = row[k];
  }
  return m;
}

inline std::string num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace mpm_test
