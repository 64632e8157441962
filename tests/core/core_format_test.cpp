// format_number must round-trip exactly (the replay guarantee rests on it) and split must keep
// empty fields (a trailing ':' in a search path, an empty choice).
#include "sim/core/format.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>

namespace tracklab {
namespace {

TEST(FormatNumber, ShortestDecimalThatParsesBack) {
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(1e-5), "1e-05");
  EXPECT_EQ(format_number(-2.5), "-2.5");
  EXPECT_EQ(format_number(3), "3");
  // 0.1 + 0.2 is not 0.3 in binary: all 17 digits are needed to say which double it is.
  EXPECT_EQ(format_number(0.1 + 0.2), "0.30000000000000004");
  for (double x : {1.0 / 3, std::numbers::pi, 6.02214076e23, -1e-300, 0.95,
                   std::numeric_limits<double>::denorm_min()})
    EXPECT_EQ(std::strtod(format_number(x).c_str(), nullptr), x) << format_number(x);
}

TEST(FormatNumber, NonFiniteValuesAreNamed) {
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(format_number(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(format_number(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(Split, KeepsEmptyFields) {
  EXPECT_EQ(split("a,,b", ','), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_EQ(split("a:", ':'), (std::vector<std::string>{"a", ""}));
  EXPECT_EQ(split(":a", ':'), (std::vector<std::string>{"", "a"}));
  EXPECT_EQ(split("abc", ','), (std::vector<std::string>{"abc"}));
  EXPECT_TRUE(split("", ',').empty());
}

// JSON (RFC 8259, section 7): quote and backslash escaped, control characters below 0x20 as
// \u00XX; everything else, UTF-8 included, passes through.
TEST(JsonQuoted, EscapesWhatJsonRequires) {
  EXPECT_EQ(json_quoted(""), "\"\"");
  EXPECT_EQ(json_quoted("a \"b\" \\c"), "\"a \\\"b\\\" \\\\c\"");
  EXPECT_EQ(json_quoted("tab\there\nend"), "\"tab\\u0009here\\u000aend\"");
  EXPECT_EQ(json_quoted("30\xc2\xb0"), "\"30\xc2\xb0\"");
}

}  // namespace
}  // namespace tracklab
