// The CSV module against RFC 4180's own examples and the files a kill or a crash leaves.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "sim/core/csv.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab {
namespace {

using Fields = std::vector<std::string>;

TEST(Csv, FieldsAreQuotedOnlyWhenTheyMustBe) {
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_line({"1", "", "x,y"}), "1,,\"x,y\"\n");
}

TEST(Csv, WhatIsWrittenReadsBackFieldForField) {
  const Fields fields = {"0", "lacr", "a \"quoted\", comma", "line\nbreak", "", "1e-05"};
  EXPECT_EQ(csv_fields(csv_line(fields)), fields);
  EXPECT_EQ(csv_fields("a,b"), (Fields{"a", "b"}));  // the line end is optional
}

TEST(Csv, ATornRecordIsTornAndAMalformedOneSaysWhy) {
  std::vector<std::string> f;
  std::string error;
  std::size_t pos = 0;
  EXPECT_EQ(read_csv_record("1,2", pos, f, error), CsvRecord::torn);  // no line end yet
  EXPECT_EQ(pos, 0u);
  EXPECT_EQ(read_csv_record("1,\"open\n", pos, f, error), CsvRecord::torn);  // inside quotes
  EXPECT_EQ(read_csv_record("1,\"x\"y\n", pos, f, error), CsvRecord::malformed);
  EXPECT_EQ(error, "text after a closing quote");
  EXPECT_EQ(read_csv_record("1,x\"y\n", pos, f, error), CsvRecord::malformed);
  EXPECT_EQ(error, "a quote inside an unquoted field");
  const std::string two = "a,b\nc,d\n";
  EXPECT_EQ(read_csv_record(two, pos, f, error), CsvRecord::complete);
  EXPECT_EQ(pos, 4u);
  EXPECT_EQ(read_csv_record(two, pos, f, error), CsvRecord::complete);
  EXPECT_EQ(f, (Fields{"c", "d"}));
  EXPECT_THROW(csv_fields("\"never closed"), std::runtime_error);
}

TEST(Csv, ATableNamesItsRowsByLineAndSaysWhenItWasCutOff) {
  test::TempDir dir;
  const auto file = dir.path() / "log.csv";
  std::ofstream(file) << "t,x\r\n0,1\r\n\n\"2\nlines\",3\n4,5";
  const CsvTable t = read_csv_table(file);
  EXPECT_EQ(t.header, (Fields{"t", "x"}));
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0], (Fields{"0", "1"}));                 // CR LF read as LF
  EXPECT_EQ(t.lines, (std::vector<std::size_t>{2, 4, 6}));  // the blank line 3 is skipped
  EXPECT_EQ(t.rows[1][0], "2\nlines");
  EXPECT_TRUE(t.truncated);
  EXPECT_EQ(t.column("x"), 1);
  EXPECT_EQ(t.column("y"), -1);
  std::ofstream(file) << "";
  EXPECT_THROW(read_csv_table(file), std::runtime_error);
  EXPECT_THROW(read_csv_table(dir.path() / "none.csv"), std::runtime_error);
}

}  // namespace
}  // namespace tracklab
