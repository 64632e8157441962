// Output files that are either complete or absent: written to a temporary PATH.<pid>-<n>.tmp of
// its own, fsync'ed, then renamed over PATH, so an interrupted or failed run never leaves a file
// that looks complete. The temporary name is new and created exclusively (O_EXCL): two writers of
// one PATH never share or truncate each other's temporary, and a planted symlink is never followed.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace tracklab {

// Writes content to path atomically. Throws std::runtime_error naming the path on any failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Whether `name` is one of AtomicFile's temporaries for a file called `target` ("log.csv").
bool is_temporary_of(const std::string& name, const std::string& target);

// Streams to its temporary; commit() makes it PATH. Destroyed without commit(), it removes the
// temporary. A failed rename keeps the temporary (the data is there) and names it in the error.
class AtomicFile {
 public:
  // Creates a new temporary beside PATH; throws naming it when it cannot (missing or unwritable
  // folder).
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
  bool keep_temp_ = false;  // the rename failed: the temporary holds the only copy
};

}  // namespace tracklab
