// Number and text formatting shared by every file tracklab writes, so a value reads back exactly.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace tracklab {

// The shortest decimal that parses back to exactly `x` ("0.1", "1e-05", "nan", "inf").
std::string format_number(double x);

// `s` as a JSON string literal, quotes included: " and \ escaped, control characters as \u00XX.
std::string json_quoted(std::string_view s);

// `s` cut at every `sep`; empty fields kept ("a,,b" -> {"a", "", "b"}), none for "" itself.
std::vector<std::string> split(const std::string& s, char sep);

}  // namespace tracklab
