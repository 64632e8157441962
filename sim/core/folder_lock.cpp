#include "sim/core/folder_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

namespace tracklab {

namespace fs = std::filesystem;

namespace {

struct Held {
  int fd = -1;
  int holders = 0;
};

// The locks this process holds, by canonical folder: flock conflicts between two open() of one
// file even within a process, so a second lock of the same folder shares the first. Counted
// under one mutex, so no thread can open the file between the last release's unlink and close.
std::mutex g_mutex;
std::map<fs::path, Held> g_held;

[[noreturn]] void fail(const fs::path& folder, const std::string& what) {
  throw std::runtime_error(folder.string() + ": " + what);
}

// The PID the holder wrote into the lock file ("" if it has not written it yet).
std::string holder_pid(int fd) {
  char buf[32] = {};
  const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
  std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid;
}

int lock_file(const fs::path& folder, const fs::path& file) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    // O_NOFOLLOW: a lock file planted as a symlink is refused, never written through.
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) fail(folder, std::string("cannot lock the output folder: ") + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string pid = err == EWOULDBLOCK ? holder_pid(fd) : std::string();
      ::close(fd);
      if (err != EWOULDBLOCK)
        fail(folder, std::string("cannot lock the output folder: ") + std::strerror(err));
      fail(folder, "in use by another tracklab process (" +
                       (pid.empty() ? std::string("pid unknown") : "pid " + pid) +
                       ") writing its outputs there; wait for it to end or choose another "
                       "output folder");
    }
    // The file locked must still be the one at the path: the last holder unlinks it on release,
    // and a file opened just before that unlink is locked by nobody else afterwards.
    struct stat by_fd {
    }, by_path{};
    if (::fstat(fd, &by_fd) != 0 || ::lstat(file.c_str(), &by_path) != 0 ||
        by_fd.st_ino != by_path.st_ino || by_fd.st_dev != by_path.st_dev) {
      ::close(fd);
      continue;
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    // Without the PID the lock still holds; a refused run then says "pid unknown".
    if (::ftruncate(fd, 0) == 0) {
      [[maybe_unused]] const ssize_t n = ::pwrite(fd, pid.data(), pid.size(), 0);
    }
    return fd;
  }
  fail(folder, "cannot lock the output folder: its lock file keeps being replaced");
}

}  // namespace

FolderLock::FolderLock(const fs::path& folder) {
  std::error_code ec;
  fs::path canonical = fs::canonical(folder, ec);
  if (ec) fail(folder, "cannot lock the output folder: " + ec.message());
  std::lock_guard<std::mutex> lock(g_mutex);
  auto it = g_held.find(canonical);
  if (it == g_held.end())
    it = g_held.emplace(canonical, Held{lock_file(folder, canonical / kFolderLockName), 0}).first;
  ++it->second.holders;
  key_ = std::move(canonical);
}

FolderLock& FolderLock::operator=(FolderLock&& other) noexcept {
  if (this != &other) {
    release();
    key_ = std::move(other.key_);
    other.key_.clear();
  }
  return *this;
}

void FolderLock::release() noexcept {
  if (key_.empty()) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  const auto it = g_held.find(key_);
  if (it != g_held.end() && --it->second.holders == 0) {
    // Unlinked while still locked, then closed: the folder is left as it was found.
    ::unlink((key_ / kFolderLockName).c_str());
    ::close(it->second.fd);
    g_held.erase(it);
  }
  key_.clear();
}

}  // namespace tracklab
