#include "sim/core/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace tracklab {
namespace {

constexpr std::size_t kBufferSize = 1 << 16;

[[noreturn]] void fail(const std::filesystem::path& p, const char* what, int err) {
  throw IoError(p.string() + ": " + what + ": " + std::strerror(err));
}

// Makes the rename itself durable; a folder that cannot be opened is not worth failing the run.
void sync_folder(const std::filesystem::path& file) {
  std::filesystem::path dir = file.parent_path();
  if (dir.empty()) dir = ".";
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Distinguishes the temporaries of one process (threads writing files of the same name).
std::atomic<unsigned long> g_counter{0};

}  // namespace

bool is_temporary_of(const std::string& name, const std::string& target) {
  // TARGET.<digits>-<digits>.tmp
  const std::string prefix = target + ".", suffix = ".tmp";
  if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
    return false;
  const std::string mid = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  const auto dash = mid.find('-');
  if (dash == std::string::npos || dash == 0 || dash + 1 == mid.size()) return false;
  for (std::size_t i = 0; i < mid.size(); ++i)
    if (i != dash && (mid[i] < '0' || mid[i] > '9')) return false;
  return true;
}

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  if (path_.empty()) throw std::runtime_error("atomic file: empty path");
  // O_EXCL fails on anything already there, a symlink included (never followed), so a name
  // taken by someone else is simply skipped.
  for (int attempt = 0; fd_ < 0; ++attempt) {
    tmp_ = path_;
    tmp_ += "." + std::to_string(::getpid()) + "-" + std::to_string(g_counter++) + ".tmp";
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd_ < 0 && (errno != EEXIST || attempt >= 1000)) fail(tmp_, "cannot create", errno);
  }
  buffer_.reserve(kBufferSize);
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !keep_temp_) ::unlink(tmp_.c_str());
}

void AtomicFile::keep_and_throw(const IoError& e) {
  keep_temp_ = true;
  throw IoError(std::string(e.what()) + "; what was written before is kept in " + tmp_.string());
}

void AtomicFile::write(std::string_view data) {
  if (committed_ || fd_ < 0) throw std::runtime_error(path_.string() + ": write after commit");
  try {
    if (buffer_.size() + data.size() > kBufferSize) flush();
    if (data.size() >= kBufferSize) {
      buffer_.assign(data);
      flush();
    } else {
      buffer_.append(data);
    }
  } catch (const IoError& e) {
    keep_and_throw(e);
  }
}

void AtomicFile::flush() {
  const char* p = buffer_.data();
  std::size_t left = buffer_.size();
  while (left > 0) {
    ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(tmp_, "write failed", errno);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  buffer_.clear();
}

void AtomicFile::commit() {
  if (committed_ || fd_ < 0) throw std::runtime_error(path_.string() + ": committed twice");
  try {
    flush();
    if (::fsync(fd_) != 0) fail(tmp_, "fsync failed", errno);
    int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail(tmp_, "close failed", errno);
  } catch (const IoError& e) {
    keep_and_throw(e);
  }
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    keep_temp_ = true;
    throw IoError(path_.string() + ": cannot rename into place: " + std::strerror(err) +
                  "; the data is kept in " + tmp_.string());
  }
  committed_ = true;
  sync_folder(path_);
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  AtomicFile file(path);
  try {
    file.write(content);
    file.commit();
  } catch (const IoError& e) {
    file.discard();
    const std::string what = e.what();  // without the note on the temporary, which goes
    throw IoError(what.substr(0, what.find("; ")));
  }
}

}  // namespace tracklab
