#include "sim/batch/runs_table.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "sim/core/atomic_file.hpp"
#include "sim/core/csv.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail_errno(const fs::path& p, const char* what, int err) {
  throw std::runtime_error(p.string() + ": " + what + ": " + std::strerror(err));
}

bool parse_index(const std::string& s, std::size_t& out) {
  auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}

std::string read_all(const fs::path& path) {
  std::error_code ec;
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path, ec)) throw std::runtime_error(path.string() + ": cannot open");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error(path.string() + ": cannot read");
  return text;
}

// The whole of `data` at the end of the file, retried past short writes and signals.
bool write_all(int fd, std::string_view data, int& err) {
  while (!data.empty()) {
    const ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      return false;
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

}  // namespace

RunsFile read_runs(const fs::path& path) {
  const std::string text = read_all(path);
  RunsFile file;
  std::size_t pos = 0, line = 1;
  std::vector<std::string> fields;
  std::string error;
  const auto where = [&](std::size_t at_line) {
    return path.string() + ":" + std::to_string(at_line);
  };
  if (read_csv_record(text, pos, fields, error) != CsvRecord::complete)
    throw std::runtime_error(where(1) + ": no complete header line");
  file.header = fields;
  file.header_line = text.substr(0, pos);
  file.complete_bytes = pos;
  line +=
      static_cast<std::size_t>(std::count(file.header_line.begin(), file.header_line.end(), '\n'));
  while (pos < text.size()) {
    const std::size_t start = pos;
    const CsvRecord result = read_csv_record(text, pos, fields, error);
    if (result == CsvRecord::torn) break;
    std::size_t index = 0;
    if (result == CsvRecord::complete) {
      if (fields.size() != file.header.size())
        error = "row has " + std::to_string(fields.size()) + " fields, the header " +
                std::to_string(file.header.size());
      else if (!parse_index(fields[0], index))
        error = "the first field is not a run index: '" + fields[0] + "'";
      else
        error.clear();
    }
    if (result == CsvRecord::malformed || !error.empty()) {
      // A bad last row is what a crash of the machine (not just the process) can leave.
      const std::size_t next = text.find('\n', start);
      const bool last = result == CsvRecord::complete
                            ? pos >= text.size()
                            : next == std::string::npos || next + 1 >= text.size();
      if (last) break;
      throw std::runtime_error(where(line) + ": " + error + " (the file is corrupt)");
    }
    const std::string row = text.substr(start, pos - start);
    file.rows.emplace(index, row);
    file.complete_bytes = pos;
    line += static_cast<std::size_t>(std::count(row.begin(), row.end(), '\n'));
  }
  return file;
}

std::set<std::size_t> read_completed(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return {};
  std::set<std::size_t> out;
  for (const auto& [index, row] : read_runs(path).rows) out.insert(index);
  return out;
}

void write_sorted(const fs::path& partial, const fs::path& out) {
  const RunsFile file = read_runs(partial);
  AtomicFile target(out);
  target.write(file.header_line);
  for (const auto& [index, row] : file.rows) target.write(row);  // std::map: ascending index
  target.commit();
}

RunsTable::RunsTable(fs::path partial, std::vector<std::string> header)
    : path_(std::move(partial)), header_(std::move(header)) {
  if (header_.empty()) throw std::invalid_argument(path_.string() + ": a runs table needs columns");
  std::error_code ec;
  if (!fs::exists(path_, ec)) write_file_atomically(path_, csv_line(header_));
  const RunsFile file = read_runs(path_);
  if (file.header != header_)
    throw std::runtime_error(path_.string() +
                             ": its header differs from this sweep's columns, so it belongs to "
                             "another sweep; remove it or write elsewhere");
  fd_ = ::open(path_.c_str(), O_RDWR | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) fail_errno(path_, "cannot open for appending", errno);
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int err = errno;
    ::close(fd_);
    fail_errno(path_, "cannot stat", err);
  }
  if (static_cast<std::uint64_t>(st.st_size) > file.complete_bytes) {
    // The torn row of an interrupted sweep: appending after it would glue two rows together.
    if (::ftruncate(fd_, static_cast<off_t>(file.complete_bytes)) != 0 || ::fsync(fd_) != 0) {
      const int err = errno;
      ::close(fd_);
      fail_errno(path_, "cannot cut off the torn last row", err);
    }
  }
  size_ = file.complete_bytes;
  for (const auto& [index, row] : file.rows) completed_.insert(index);
}

RunsTable::~RunsTable() {
  if (fd_ >= 0) ::close(fd_);
}

void RunsTable::append(const std::vector<std::string>& fields) {
  if (fields.size() != header_.size())
    throw std::invalid_argument(path_.string() + ": row has " + std::to_string(fields.size()) +
                                " fields, the header " + std::to_string(header_.size()));
  std::size_t index = 0;
  if (!parse_index(fields[0], index))
    throw std::invalid_argument(path_.string() + ": the first field is not a run index: '" +
                                fields[0] + "'");
  const std::string line = csv_line(fields);
  const std::lock_guard lock(mutex_);
  if (completed_.count(index))
    throw std::invalid_argument(path_.string() + ": run " + fields[0] + " already has a row");
  int err = 0;
  // No fdatasync per row: once write() returns the row is the kernel's, so a killed process
  // (Ctrl-C, SIGKILL, an OOM kill) loses nothing; only a machine crash can tear the last row,
  // which a resume cuts off. A sync per row cost ~50 ms on an overlay filesystem, a third of a
  // 10-s run.
  if (!write_all(fd_, line, err)) {
    if (err == 0) err = errno;
    // Leave whole rows only, so later appends (or a resume) do not start inside this one.
    if (::ftruncate(fd_, static_cast<off_t>(size_)) != 0) {
      // The write's error is the one to report; a resume cuts a torn row off in any case.
    }
    fail_errno(path_, "cannot append a row", err);
  }
  size_ += line.size();
  completed_.insert(index);
}

bool RunsTable::has(std::size_t index) const {
  const std::lock_guard lock(mutex_);
  return completed_.count(index) > 0;
}

std::set<std::size_t> RunsTable::completed() const {
  const std::lock_guard lock(mutex_);
  return completed_;
}

}  // namespace tracklab::session
