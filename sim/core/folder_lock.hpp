// One writer per output folder at a time, across processes: an flock(2) on FOLDER/.tracklab.lock.
// The kernel drops the lock when the holder exits however it exits, so a killed run never leaves
// a stale lock behind; the file also records the holder's PID for the refusal message.
#pragma once

#include <filesystem>

namespace tracklab {

// The lock file's name inside a locked folder.
inline constexpr const char* kFolderLockName = ".tracklab.lock";

// A held lock on a folder; movable, released (and its file removed) when the last holder in this
// process lets go.
class FolderLock {
 public:
  FolderLock() = default;  // holds nothing
  // Locks an existing folder, or shares the lock this process already holds on it (a command and
  // the run loop it calls lock the same folder). Throws naming the folder and the holder's PID
  // when another process holds it, or naming the folder when it cannot be locked at all.
  explicit FolderLock(const std::filesystem::path& folder);
  ~FolderLock() { release(); }
  FolderLock(FolderLock&& other) noexcept : key_(std::move(other.key_)) { other.key_.clear(); }
  FolderLock& operator=(FolderLock&& other) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  bool held() const { return !key_.empty(); }  // false for a default-constructed or released one
  void release() noexcept;                     // lets go before destruction; idempotent

 private:
  std::filesystem::path key_;  // the folder, canonical; empty when nothing is held
};

}  // namespace tracklab
