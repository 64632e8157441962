// runs.csv of a sweep, kept so that no interruption loses a finished run or leaves half a row.
//
// During the sweep rows go, in the order runs finish, to runs.csv.partial: its header is fixed
// when it is created, and each row is one write() of the whole line, so a killed process leaves
// whole rows (a machine crash at most one torn last row). Resuming reopens it, cuts the torn row
// off and appends. At the end write_sorted() rewrites it as runs.csv sorted by index (the first
// column), byte-identical whatever order the rows arrived in. Fields are quoted per RFC 4180
// (lines end in "\n", not "\r\n", like every CSV tracklab writes).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "sim/core/csv.hpp"

namespace tracklab::session {

// What a runs file holds up to its last complete row.
struct RunsFile {
  std::vector<std::string> header;
  std::string header_line;                  // as written, "\n" included
  std::map<std::size_t, std::string> rows;  // index -> its line as written; first one kept
  std::uint64_t complete_bytes = 0;         // end of the last complete row; after it: torn
};

// Reads a runs file. A last row cut short (no final "\n", or the wrong field count) is torn and
// left out; a bad row with more after it is corruption and throws std::runtime_error
// "FILE:LINE: what", as does a missing file or header.
RunsFile read_runs(const std::filesystem::path& path);

// Indices of the complete rows of `path`; empty when it does not exist.
std::set<std::size_t> read_completed(const std::filesystem::path& path);

// Writes `partial`'s complete rows to `out` sorted by index, atomically (tmp + rename).
void write_sorted(const std::filesystem::path& partial, const std::filesystem::path& out);

// The append-only runs.csv.partial of one sweep. append() may be called from several threads.
class RunsTable {
 public:
  // Creates `partial` holding only the header (atomically), or reopens it to resume: its header
  // must equal `header` (else it belongs to another sweep and this throws) and a torn last row
  // is truncated away.
  RunsTable(std::filesystem::path partial, std::vector<std::string> header);
  ~RunsTable();
  RunsTable(const RunsTable&) = delete;
  RunsTable& operator=(const RunsTable&) = delete;

  // Appends one row, fields[0] being the run index: durable when this returns. Throws
  // std::invalid_argument for a wrong field count, a bad or repeated index; std::runtime_error
  // (the file left as it was) when the write fails.
  void append(const std::vector<std::string>& fields);

  bool has(std::size_t index) const;        // that run's row is already in the file
  std::set<std::size_t> completed() const;  // every index in the file
  const std::vector<std::string>& header() const { return header_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::vector<std::string> header_;
  int fd_ = -1;
  std::uint64_t size_ = 0;  // bytes in the file: every row whole
  std::set<std::size_t> completed_;
  mutable std::mutex mutex_;
};

}  // namespace tracklab::session
