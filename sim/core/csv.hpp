// The one CSV module: every CSV tracklab writes or reads back (runs.csv, summaries, logs, the
// excitation log) goes through these. RFC 4180 quoting; lines end in "\n", not "\r\n".
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace tracklab {

// One field as CSV: quoted, inner quotes doubled, when it holds a comma, quote, CR or LF.
std::string csv_field(std::string_view field);

// The fields as one CSV line, "\n" included.
std::string csv_line(const std::vector<std::string>& fields);

enum class CsvRecord { complete, torn, malformed };

// Reads the record starting at `pos` of `text` into `fields`; when complete, `pos` moves past
// its "\n". Running out of text (outside or inside quotes) is a torn record, not an error: that
// is what a kill in the middle of a write leaves. Malformed: `error` says why.
CsvRecord read_csv_record(std::string_view text, std::size_t& pos, std::vector<std::string>& fields,
                          std::string& error);

// The fields of one record, its final "\n" optional. Throws std::runtime_error on a malformed
// or unterminated quote.
std::vector<std::string> csv_fields(std::string_view record);

// A whole CSV file with a header line: what every log reader (log.csv, excite.csv) starts from.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // blank lines left out; a final "\r" dropped
  std::vector<std::size_t> lines;              // each row's line number in the file, from 1
  bool truncated = false;  // the last row has no line end: the file was cut off mid-write
  int column(std::string_view name) const;  // index of a header field, -1 if none
};

// Throws std::runtime_error "FILE: what" when the file cannot be read, "FILE:LINE: what" for an
// empty file or a malformed quote. Field counts are the caller's to check, with its own words.
CsvTable read_csv_table(const std::filesystem::path& file);

}  // namespace tracklab
