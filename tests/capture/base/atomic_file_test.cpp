// AtomicFile (capture/base/atomic_file.h): the target appears whole or not at all, and a process
// killed by an interrupt while writing leaves neither the target nor its temporary behind.
#include "capture/base/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>

#include "tests/support/test_support.h"

namespace ptm {
namespace {
namespace fs = std::filesystem;

int EntriesIn(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, TheTargetAppearsOnlyOnCommitAndAnAbandonedTemporaryIsRemoved) {
  test::TempDir dir;
  {
    AtomicFile file(dir / "out.bin");
    std::ofstream(file.temp_path()) << "half";
    EXPECT_FALSE(fs::exists(dir / "out.bin"));
    EXPECT_TRUE(fs::exists(file.temp_path()));
  }  // Never committed: an exception, an early return.
  EXPECT_EQ(EntriesIn(dir.path()), 0);
  AtomicFile file(dir / "out.bin");
  std::ofstream(file.temp_path()) << "whole";
  file.Commit();
  EXPECT_TRUE(fs::exists(dir / "out.bin"));
  EXPECT_EQ(EntriesIn(dir.path()), 1);
}

// A child process opens temporaries for two targets, signals itself mid-write and must die of
// that signal (exit status says so) with its temporaries gone, for each of the signals an
// interrupted stage meets.
TEST(AtomicFile, AnInterruptRemovesTheTemporariesInFlight) {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    test::TempDir dir;
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      AtomicFile a(dir / "a.ptm"), b(dir / "b.png");
      std::ofstream(a.temp_path()) << "half of a";
      std::ofstream(b.temp_path()) << "half of b";
      if (!fs::exists(a.temp_path()) || !fs::exists(b.temp_path())) _exit(10);
      raise(sig);
      _exit(11);  // Not reached: the signal's default action ends the process.
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "signal " << sig << ": exit status " << status;
    EXPECT_EQ(WTERMSIG(status), sig);
    EXPECT_EQ(EntriesIn(dir.path()), 0) << "signal " << sig << " left files behind";
  }
}

}  // namespace
}  // namespace ptm
