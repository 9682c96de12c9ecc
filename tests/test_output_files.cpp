// mpm::write_files_atomic, which writes every multi-file output (mpm plan --out, pareto --out):
// a write that fails part-way leaves each target as it was, an earlier run's files included.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_runner.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/plan_json.hpp"

namespace {

namespace fs = std::filesystem;
using mpm_test::fresh_path;
using mpm_test::slurp;

int entries(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(WriteFilesAtomic, AFailedWriteLeavesAnEarlierRunsFilesAsTheyWere) {
  const fs::path dir = fresh_path("out");
  fs::create_directories(dir);
  const std::string a = (dir / "trajectory.json").string(), b = (dir / "samples.csv").string();
  std::ofstream(a) << "old a";
  std::ofstream(b) << "old b";
  // In a child limited to 1 MiB per file, the second file (2 MiB) fails after the first was
  // written in full: the child reports whether the failure was the InputError it should be.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // the write then fails with EFBIG instead of killing the child
    const rlimit limit{1 << 20, 1 << 20};
    setrlimit(RLIMIT_FSIZE, &limit);
    try {
      mpm::write_files_atomic({{a, "new a"}, {b, std::string(2 << 20, 'x')}});
    } catch (const mpm::InputError& e) {
      const std::string m = e.what();
      _exit(m.find(b) != std::string::npos && m.find("write failed") != std::string::npos ? 0 : 2);
    }
    _exit(1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: no error; 2: another message";
  EXPECT_EQ(slurp(a), "old a");
  EXPECT_EQ(slurp(b), "old b");
  EXPECT_EQ(entries(dir), 2) << "no temporary left behind";
  // Without the limit both are replaced.
  mpm::write_files_atomic({{a, "new a"}, {b, "new b"}});
  EXPECT_EQ(slurp(a), "new a");
  EXPECT_EQ(slurp(b), "new b");
  EXPECT_EQ(entries(dir), 2);
}

}  // namespace
