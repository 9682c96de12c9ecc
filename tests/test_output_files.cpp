// mpm::write_files_atomic, which writes every multi-file output (mpm plan --out, pareto --out):
// a write or a rename that fails part-way leaves each target as it was, an earlier run's files
// included.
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

// The folder changes under the write between two renames (here: the second target becomes a
// folder with a file in it, so its rename fails). The first file, already renamed, is put back as
// the earlier run left it; the third, which did not exist, is not created; nothing temporary is
// left behind, and the error names the file that failed.
TEST(WriteFilesAtomic, AFailedRenamePutsBackTheFilesAlreadyRenamed) {
  const fs::path dir = fresh_path("out_rename");
  fs::create_directories(dir);
  const std::string a = (dir / "trajectory.json").string(), b = (dir / "knots.csv").string(),
                    c = (dir / "samples.csv").string();
  std::ofstream(a) << "old a";
  std::ofstream(b) << "old b";
  try {
    mpm::write_files_atomic({{a, "new a"}, {b, "new b"}, {c, "new c"}}, [&](size_t i) {
      if (i != 1) return;
      EXPECT_EQ(slurp(a), "new a");  // the first rename happened
      fs::remove(b);
      fs::create_directories(fs::path(b) / "inside");
    });
    ADD_FAILURE() << "no error";
  } catch (const mpm::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(b), std::string::npos) << m;
    EXPECT_NE(m.find("cannot rename"), std::string::npos) << m;
  }
  EXPECT_EQ(slurp(a), "old a");
  EXPECT_TRUE(fs::is_directory(b));  // what changed the folder is left alone
  EXPECT_FALSE(fs::exists(c));
  EXPECT_EQ(entries(dir), 2) << "trajectory.json and the folder only: no temporary, no kept copy";
  // A new file that the failed write had created is removed again.
  fs::remove_all(b);
  fs::remove(a);
  try {
    mpm::write_files_atomic({{a, "new a"}, {b, "new b"}}, [&](size_t i) {
      if (i == 1) fs::create_directories(fs::path(b) / "inside");
    });
    ADD_FAILURE() << "no error";
  } catch (const mpm::InputError&) {}
  EXPECT_FALSE(fs::exists(a));
  EXPECT_EQ(entries(dir), 1);
  // And when nothing changes, all three are replaced and nothing else stays.
  fs::remove_all(b);
  std::ofstream(a) << "old a";
  mpm::write_files_atomic({{a, "new a"}, {b, "new b"}, {c, "new c"}});
  EXPECT_EQ(slurp(a), "new a");
  EXPECT_EQ(slurp(b), "new b");
  EXPECT_EQ(slurp(c), "new c");
  EXPECT_EQ(entries(dir), 3);
}

}  // namespace
