// Output files that are either complete or absent: written to PATH.tmp, fsync'ed, then renamed
// over PATH, so an interrupted or failed run never leaves a file that looks complete.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace tracklab {

// Writes content to path atomically. Throws std::runtime_error naming the path on any failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Streams to PATH.tmp; commit() makes it PATH. Destroyed without commit(), it removes PATH.tmp.
class AtomicFile {
 public:
  // Creates (truncates) PATH.tmp; throws naming it when it cannot (missing or unwritable folder).
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(std::string_view data);  // buffered; throws on a write error (disk full, ...)
  void commit();                      // flush, fsync, rename to PATH, fsync the folder; once only
  bool committed() const { return committed_; }
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temp_path() const { return tmp_; }

 private:
  void flush();
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  std::string buffer_;
  bool committed_ = false;
};

}  // namespace tracklab
