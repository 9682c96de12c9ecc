// mpm::read_input_file, the one reader of every input file (robot, task, result, model,
// dataset): what it reads, what it refuses, and that a pipe or device that never ends cannot
// hang it.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "cli_runner.hpp"
#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"

namespace {

namespace fs = std::filesystem;
using mpm_test::fresh_path;

// The InputError's message, or "" when none was thrown.
std::string refusal(const std::string& path, std::size_t max_bytes = mpm::kMaxInputFileBytes) {
  try {
    (void)mpm::read_input_file(path, "the test file", max_bytes);
  } catch (const mpm::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ReadInputFile, ReturnsEveryByteOfARegularFile) {
  const std::string path = fresh_path("bytes.bin").string();
  std::string bytes;
  for (int i = 0; i < 200000; ++i) bytes.push_back(static_cast<char>(i * 7919 % 256));  // NULs included
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(mpm::read_input_file(path, "the test file"), bytes);
  // Exactly at the bound is read; one byte more is refused with the bound in the message.
  EXPECT_EQ(mpm::read_input_file(path, "the test file", bytes.size()), bytes);
  const std::string m = refusal(path, bytes.size() - 1);
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("larger than"), std::string::npos) << m;
}

TEST(ReadInputFile, RefusesFoldersDevicesAndMissingFilesNamingThePath) {
  const std::string dir = fresh_path("a-folder").string();
  fs::create_directories(dir);
  std::string m = refusal(dir);
  EXPECT_NE(m.find(dir), std::string::npos) << m;
  EXPECT_NE(m.find("is a directory"), std::string::npos) << m;
  for (const char* dev : {"/dev/zero", "/dev/urandom", "/dev/null"}) {
    m = refusal(dev);
    EXPECT_NE(m.find(dev), std::string::npos) << m;
    EXPECT_NE(m.find("a character device, not a regular file"), std::string::npos) << m;
  }
  const std::string missing = fresh_path("absent.yaml").string();
  m = refusal(missing);
  EXPECT_NE(m.find("cannot open the test file"), std::string::npos) << m;
  EXPECT_NE(m.find("No such file"), std::string::npos) << m;
  EXPECT_EQ(m.find(" is larger"), std::string::npos) << m;
}

// A writer thread feeding a FIFO `total` bytes (or without end when total < 0) until the reader
// closes it.
struct FifoWriter {
  std::string path;
  std::thread thread;
  FifoWriter(const std::string& p, long total) : path(p) {
    std::signal(SIGPIPE, SIG_IGN);  // the reader closing first ends the writer with EPIPE, not a signal
    if (mkfifo(path.c_str(), 0600) != 0) throw std::runtime_error("mkfifo failed");
    thread = std::thread([this, total] {
      const int fd = open(path.c_str(), O_WRONLY);
      if (fd < 0) return;
      const std::string chunk(4096, 'x');
      for (long sent = 0; total < 0 || sent < total;) {
        const long n = total < 0 ? 4096 : std::min<long>(4096, total - sent);
        if (write(fd, chunk.data(), static_cast<size_t>(n)) <= 0) break;
        sent += n;
      }
      close(fd);
    });
  }
  ~FifoWriter() { thread.join(); }
};

// A FIFO that nobody writes to: an error naming the path after the wait, not a hang; a writer
// that opens it late (within the wait) is read.
TEST(ReadInputFile, FifoWithoutAWriterIsAnErrorNotAHang) {
  const std::string path = fresh_path("lonely.fifo").string();
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    mpm::read_input_file(path, "the test file", mpm::kMaxInputFileBytes, 0.3);
    ADD_FAILURE() << "read a FIFO without a writer";
  } catch (const mpm::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find("no process writes"), std::string::npos) << m;
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const int fd = open(path.c_str(), O_WRONLY);
    if (fd < 0) return;
    if (write(fd, "abc", 3) != 3) ADD_FAILURE() << "write";
    close(fd);
  });
  EXPECT_EQ(mpm::read_input_file(path, "the test file", mpm::kMaxInputFileBytes, 10), "abc");
  late.join();
}

TEST(ReadInputFile, ReadsAPipeToItsEndAndStopsAPipeThatNeverEnds) {
  {
    FifoWriter w(fresh_path("finite.fifo").string(), 100000);
    EXPECT_EQ(mpm::read_input_file(w.path, "the test file"), std::string(100000, 'x'));
  }
  {
    FifoWriter w(fresh_path("endless.fifo").string(), -1);
    const std::string m = refusal(w.path, std::size_t{1} << 20);
    EXPECT_NE(m.find("larger than 1 MiB"), std::string::npos) << m;
  }
}

}  // namespace
