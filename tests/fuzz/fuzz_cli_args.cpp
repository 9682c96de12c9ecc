// libFuzzer target: the command line of `mpm` — the real parser of apps/mpm/main.cpp (CLI11, every
// subcommand and option registered as in the shipped binary) and the argument checks after it.
// main.cpp is compiled into this target with -Dmain=mpm_cli_main (tests/fuzz/CMakeLists.txt); it
// is not edited.
//
// The input is split at NUL and newline bytes into at most 32 words: argv[1..]. So that every
// input finishes in milliseconds and touches nothing:
//  - inputs with a word containing '/' are skipped, and each run happens in an empty private
//    scratch folder (the working directory during the call), so a file name can only name a
//    file that does not exist (or the folder itself);
//  - after every word naming a subcommand that would do real work with the embedded robot (plan,
//    pareto, workspace, profile, simulate, view, plot, dataset, train) the words
//    `--robot missing-robot.yaml` are inserted: such a command then parses and checks its
//    arguments and stops at the missing robot file, before any solve, simulation, training,
//    sampling or exec of Python. model, fk, ik, dynamics, nefik eval|ik, online and evaluate run
//    for real (microseconds; the last three stop at their missing model file).
// The oracle: the exit code is 0 (success, --help, --version) or 2 (bad input) and a non-zero
// exit code comes with an "mpm: error: " message; 3 ("mpm: internal error", a non-InputError
// exception) or anything else aborts; no file may appear in the scratch folder.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_common.hpp"

int mpm_cli_main(int argc, char** argv);  // apps/mpm/main.cpp, renamed

namespace {

constexpr std::size_t kMaxWords = 32;
const char* const kHeavy[] = {"plan", "pareto", "workspace", "profile", "simulate", "view", "plot", "dataset", "train"};
constexpr const char* kMissingRobot = "missing-robot.yaml";

bool is_heavy(const std::string& w) {
  for (const char* h : kHeavy)
    if (w == h) return true;
  return false;
}

// Restores a stream's buffer on scope exit (also when an assertion aborts: then it no longer
// matters).
struct Redirect {
  std::ostream& stream;
  std::streambuf* old;
  Redirect(std::ostream& s, std::streambuf* to) : stream(s), old(s.rdbuf(to)) {}
  ~Redirect() { stream.rdbuf(old); }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> words{"mpm"};
  {
    std::string w;
    for (std::size_t i = 0; i <= size && words.size() <= kMaxWords; ++i) {
      if (i == size || data[i] == '\0' || data[i] == '\n') {
        words.push_back(w);
        w.clear();
      } else {
        w += static_cast<char>(data[i]);
      }
    }
  }
  std::vector<std::string> args;
  for (const std::string& w : words) {
    if (w.find('/') != std::string::npos) return 0;
    args.push_back(w);
    if (is_heavy(w)) {
      args.push_back("--robot");
      args.push_back(kMissingRobot);
    }
  }
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  static const std::filesystem::path& dir = mpm_fuzz::scratch_dir();
  const std::filesystem::path cwd = std::filesystem::current_path();
  if (::chdir(dir.c_str()) != 0) mpm_fuzz::fail("cannot enter the scratch folder " + dir.string());
  std::ostringstream out, err;
  int rc = 0;
  {
    const Redirect o(std::cout, out.rdbuf()), e(std::cerr, err.rdbuf());
    rc = mpm_cli_main(static_cast<int>(args.size()), argv.data());
  }
  if (::chdir(cwd.c_str()) != 0) mpm_fuzz::fail("cannot return to " + cwd.string());

  std::string cmd;
  for (std::size_t i = 1; i < args.size(); ++i) cmd += (i > 1 ? " '" : "'") + args[i] + "'";
  if (rc != 0 && rc != 2)
    mpm_fuzz::fail("mpm " + cmd + " exited with " + std::to_string(rc) + "; stderr:\n" + err.str());
  if (rc == 2 && err.str().rfind("mpm: error: ", 0) != 0)
    mpm_fuzz::fail("mpm " + cmd + " exited with 2 without an 'mpm: error: ' message; stderr:\n" + err.str());
  if (!std::filesystem::is_empty(dir))
    mpm_fuzz::fail("mpm " + cmd + " left a file in " + dir.string() + ": " +
                   std::filesystem::directory_iterator(dir)->path().filename().string());
  return 0;
}
