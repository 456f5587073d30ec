// An interrupted run (SIGINT / SIGTERM) leaves no partial file or folder: a long `texel synth`
// is stopped while it writes, and its output folder must not exist, nor any temporary beside it.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "support/test_support.h"
#include "texel/core/interrupt.h"
#include "texel/io/atomic_file.h"

using namespace texel::test;
namespace fs = std::filesystem;

namespace {

// Starts `texel synth` into dir/out, waits until its temporary folder holds files, sends signo;
// returns the exit status.
int interrupted_synth(const fs::path& dir, int signo) {
  const fs::path out = dir / "out";
  const pid_t pid = fork();
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);
    dup2(devnull, STDOUT_FILENO);
    execl(TEXEL_CLI, TEXEL_CLI, "synth", "--out", out.c_str(), "--scans", "60", "--color-size", "640x480",
          "--depth-size", "320x240", static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait for the temporary folder to fill (the run is under way), at most 60 s.
  const auto start = std::chrono::steady_clock::now();
  bool writing = false;
  while (!writing && std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().filename().string().rfind(".out.tmp-", 0) != 0) continue;
      std::error_code ec;
      for (auto it = fs::recursive_directory_iterator(e.path(), ec); !ec && it != fs::recursive_directory_iterator();
           it.increment(ec))
        if (it->is_regular_file(ec)) writing = true;
    }
    if (!writing) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(writing) << "synth never started writing";
  kill(pid, signo);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void expect_nothing_left(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir)) ADD_FAILURE() << "left behind: " << e.path();
}

}  // namespace

TEST(Interrupt, SigintDuringSynthLeavesNothing) {
  const fs::path dir = temp_dir();
  EXPECT_EQ(interrupted_synth(dir, SIGINT), 128 + SIGINT);
  expect_nothing_left(dir);
}

TEST(Interrupt, SigtermDuringSynthLeavesNothing) {
  const fs::path dir = temp_dir();
  EXPECT_EQ(interrupted_synth(dir, SIGTERM), 128 + SIGTERM);
  expect_nothing_left(dir);
}

// A single-file output (render's PNG, export's PLY) refuses to commit once a signal has arrived,
// as a staged folder does: `texel render ... && next` must not carry on after a Ctrl-C. In a
// child process, since the handler then arms the forced exit.
TEST(Interrupt, AStagedFileIsNotCommittedAfterASignal) {
  const fs::path dir = temp_dir();
  const pid_t pid = fork();
  if (pid == 0) {
    texel::install_interrupt_handlers();
    raise(SIGINT);
    int code = 3;
    try {
      texel::write_file_atomic(dir / "out.txt", "bytes");
      code = 1;
    } catch (const texel::Interrupted&) {
      code = 0;
    } catch (...) {
      code = 2;
    }
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: committed, 2: another error";
  expect_nothing_left(dir);
}
