// Output folders owned by one process at a time: a second process is refused with the holder's
// PID, the lock dies with its holder (no stale lock after a kill), one process shares its own
// lock, and a planted symlink is never written through.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "sim/core/folder_lock.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::FolderLock;

namespace {

std::string error_of(const fs::path& folder) {
  try {
    FolderLock lock(folder);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// A child process holding the lock on `folder` until killed; returns its PID once it holds it.
pid_t hold_in_child(const fs::path& folder) {
  int ready[2];
  if (pipe(ready) != 0) return -1;
  const pid_t pid = fork();
  if (pid == 0) {
    close(ready[0]);
    try {
      FolderLock lock(folder);
      const char ok = 1;
      if (write(ready[1], &ok, 1) != 1) _exit(2);
      for (;;) pause();
    } catch (...) {
      _exit(1);
    }
  }
  close(ready[1]);
  char ok = 0;
  const bool held = read(ready[0], &ok, 1) == 1;  // blocks until the child holds it or dies
  close(ready[0]);
  return held ? pid : -1;
}

void kill_and_reap(pid_t pid) {
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
}

}  // namespace

TEST(FolderLock, SecondProcessIsRefusedWithTheHoldersPid) {
  tracklab::test::TempDir dir("tracklab_lock");
  const pid_t child = hold_in_child(dir.path());
  ASSERT_GT(child, 0);
  const std::string e = error_of(dir.path());
  kill_and_reap(child);
  EXPECT_NE(e.find(dir.path().string()), std::string::npos) << e;
  EXPECT_NE(e.find("pid " + std::to_string(child)), std::string::npos) << e;
}

TEST(FolderLock, AKilledHolderLeavesNoStaleLock) {
  tracklab::test::TempDir dir("tracklab_lock");
  const pid_t child = hold_in_child(dir.path());
  ASSERT_GT(child, 0);
  kill_and_reap(child);  // SIGKILL: no destructor ran, the lock file is still there
  EXPECT_TRUE(fs::exists(dir.path() / tracklab::kFolderLockName));
  EXPECT_EQ(error_of(dir.path()), "") << "the kernel released the dead holder's lock";
}

TEST(FolderLock, OneProcessSharesItsLockAndLeavesTheFolderAsFound) {
  tracklab::test::TempDir dir("tracklab_lock");
  {
    FolderLock outer(dir.path());
    FolderLock inner(dir.path() / ".");  // the same folder spelt differently: shared, not refused
    EXPECT_TRUE(outer.held());
    EXPECT_TRUE(inner.held());
    inner.release();
    // Still held by `outer`: another open of the lock file (as another process makes) is refused.
    const int fd = ::open((dir.path() / tracklab::kFolderLockName).c_str(), O_RDONLY | O_CLOEXEC);
    ASSERT_GE(fd, 0);
    EXPECT_NE(::flock(fd, LOCK_EX | LOCK_NB), 0);
    ::close(fd);
  }
  EXPECT_TRUE(fs::is_empty(dir.path())) << "the lock file goes with the last holder";
  EXPECT_EQ(error_of(dir.path()), "");
}

TEST(FolderLock, SymlinkedLockFileIsNotFollowed) {
  tracklab::test::TempDir dir("tracklab_lock");
  const fs::path victim = dir.path() / "victim.txt";
  std::ofstream(victim) << "precious";
  fs::create_directory(dir.path() / "out");
  fs::create_symlink(victim, dir.path() / "out" / tracklab::kFolderLockName);
  const std::string e = error_of(dir.path() / "out");
  EXPECT_NE(e.find("cannot lock"), std::string::npos) << e;
  std::ifstream in(victim);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "precious");
}

TEST(FolderLock, MissingFolderIsNamed) {
  tracklab::test::TempDir dir("tracklab_lock");
  const std::string e = error_of(dir.path() / "no" / "such");
  EXPECT_NE(e.find("no/such"), std::string::npos) << e;
}
