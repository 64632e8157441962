#include "sim/core/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace tracklab {

std::string csv_field(std::string_view field) {
  if (field.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(field);
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + '"';
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    line += csv_field(fields[i]);
  }
  return line + '\n';
}

CsvRecord read_csv_record(std::string_view s, std::size_t& pos, std::vector<std::string>& fields,
                          std::string& error) {
  fields.assign(1, "");
  std::size_t i = pos;
  bool at_field_start = true;
  while (i < s.size()) {
    const char c = s[i];
    if (at_field_start && c == '"') {
      ++i;
      for (;;) {
        if (i >= s.size()) return CsvRecord::torn;
        if (s[i] == '"') {
          if (i + 1 < s.size() && s[i + 1] == '"') {
            fields.back() += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        fields.back() += s[i++];
      }
      if (i >= s.size()) return CsvRecord::torn;
      if (s[i] != ',' && s[i] != '\n') {
        error = "text after a closing quote";
        return CsvRecord::malformed;
      }
      at_field_start = false;
      continue;
    }
    if (c == ',') {
      fields.emplace_back();
      at_field_start = true;
    } else if (c == '\n') {
      pos = i + 1;
      return CsvRecord::complete;
    } else if (c == '"') {
      error = "a quote inside an unquoted field";
      return CsvRecord::malformed;
    } else {
      fields.back() += c;
      at_field_start = false;
    }
    ++i;
  }
  return CsvRecord::torn;
}

std::vector<std::string> csv_fields(std::string_view record) {
  std::string text(record);
  if (text.empty() || text.back() != '\n') text += '\n';
  std::size_t pos = 0;
  std::vector<std::string> fields;
  std::string error;
  switch (read_csv_record(text, pos, fields, error)) {
    case CsvRecord::complete:
      if (pos != text.size()) throw std::runtime_error("CSV: more than one record in one line");
      return fields;
    case CsvRecord::torn:
      throw std::runtime_error("CSV: a quoted field is not closed");
    case CsvRecord::malformed:
      break;
  }
  throw std::runtime_error("CSV: " + error);
}

int CsvTable::column(std::string_view name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

CsvTable read_csv_table(const std::filesystem::path& file) {
  std::error_code ec;
  std::ifstream in(file, std::ios::binary);
  if (!in || std::filesystem::is_directory(file, ec))
    throw std::runtime_error(file.string() +
                             ": cannot open: " + std::strerror(errno ? errno : EISDIR));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error(file.string() + ": cannot read");
  CsvTable t;
  if (!text.empty() && text.back() != '\n') {
    t.truncated = true;
    text += '\n';
  }
  std::size_t pos = 0, line = 1;
  std::vector<std::string> fields;
  std::string error;
  while (pos < text.size()) {
    const std::size_t start = pos;
    const CsvRecord r = read_csv_record(text, pos, fields, error);
    if (r == CsvRecord::torn) error = "a quoted field is not closed";
    if (r != CsvRecord::complete)
      throw std::runtime_error(file.string() + ":" + std::to_string(line) + ": " + error);
    const std::size_t at = line;
    line +=
        static_cast<std::size_t>(std::count(text.begin() + static_cast<std::ptrdiff_t>(start),
                                            text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
    if (!fields.back().empty() && fields.back().back() == '\r') fields.back().pop_back();
    if (fields.size() == 1 && fields[0].empty()) continue;  // a blank line
    if (t.header.empty()) {
      t.header = fields;
      continue;
    }
    t.rows.push_back(fields);
    t.lines.push_back(at);
  }
  if (t.header.empty()) throw std::runtime_error(file.string() + ":1: empty file, no header");
  return t;
}

}  // namespace tracklab
