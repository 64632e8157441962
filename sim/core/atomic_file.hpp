// Output files that are either complete or absent: written to a temporary PATH.<pid>-<n>.tmp of
// its own, fsync'ed, then renamed over PATH, so an interrupted or failed run never leaves a file
// that looks complete. The temporary name is new and created exclusively (O_EXCL): two writers of
// one PATH never share or truncate each other's temporary, and a planted symlink is never followed.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace tracklab {

// An output that could not be written (a full disk, an I/O error): not the fault of the run that
// produced it. A batch stops on it (the run can be retried) instead of counting a failed run.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writes content to path atomically. Throws IoError naming the path on any failure; no
// temporary is left (the caller still has the content).
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Whether `name` is one of AtomicFile's temporaries for a file called `target` ("log.csv").
bool is_temporary_of(const std::string& name, const std::string& target);

// Streams to its temporary; commit() makes it PATH. Destroyed without commit(), it removes the
// temporary. A failed write, fsync or rename keeps the temporary (what reached it is the only
// copy: a run's log up to the full disk) and names it in the IoError.
class AtomicFile {
 public:
  // Creates a new temporary beside PATH; throws naming it when it cannot (missing or unwritable
  // folder).
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(std::string_view data);  // buffered; throws IoError on a write error (disk full)
  void commit();                      // flush, fsync, rename to PATH, fsync the folder; once only
  // Removes the temporary on destruction even after a failure (the caller holds the data).
  void discard() noexcept { keep_temp_ = false; }
  bool committed() const { return committed_; }
  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temp_path() const { return tmp_; }

 private:
  void flush();
  [[noreturn]] void keep_and_throw(const IoError& e);
  std::filesystem::path path_, tmp_;
  int fd_ = -1;
  std::string buffer_;
  bool committed_ = false;
  bool keep_temp_ = false;  // the rename failed: the temporary holds the only copy
};

}  // namespace tracklab
