// Recorded trajectories from CSV: interpolation by hand, and every malformed file rejected with
// its name and line.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "sim/experiment/trajectory.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab {
namespace {

namespace fs = std::filesystem;

class CsvTrajectoryTest : public ::testing::Test {
 protected:
  fs::path write(const std::string& name, const std::string& content) {
    fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  // The error message for loading content, which must name the file and "file:line".
  std::string error_of(const std::string& content, int line) {
    fs::path p = write("bad.csv", content);
    try {
      load_csv_trajectory(p);
    } catch (const std::runtime_error& e) {
      std::string msg = e.what();
      std::string where = p.string() + (line > 0 ? ":" + std::to_string(line) + ":" : ":");
      EXPECT_NE(msg.find(where), std::string::npos) << "expected '" << where << "' in: " << msg;
      return msg;
    }
    ADD_FAILURE() << "no error for:\n" << content;
    return {};
  }
  test::TempDir tmp_{"tracklab_csv"};
  fs::path dir_ = tmp_.path();
};

// Rows (0; 0,0) (1; 1,0) (3; 1,2): on [0,1] it moves at (1,0) m/s, on [1,3] at (0,1) m/s.
TEST_F(CsvTrajectoryTest, InterpolatesLinearlyAndHoldsAfterTheEnd) {
  auto tr = load_csv_trajectory(write("ok.csv", "t,x,y\n0,0,0\n1,1,0\n3,1,2\n"));
  EXPECT_DOUBLE_EQ(tr->duration(), 3.0);
  EXPECT_EQ(tr->initial_heading(), 0.0);
  EXPECT_DOUBLE_EQ(tr->position(0.5).x(), 0.5);
  EXPECT_DOUBLE_EQ(tr->position(0.5).y(), 0.0);
  EXPECT_DOUBLE_EQ(tr->position(2.0).x(), 1.0);
  EXPECT_DOUBLE_EQ(tr->position(2.0).y(), 1.0);
  EXPECT_DOUBLE_EQ(tr->position(1.0).x(), 1.0);  // exactly at a knot
  EXPECT_DOUBLE_EQ(tr->velocity(0.5).x(), 1.0);
  EXPECT_DOUBLE_EQ(tr->velocity(2.0).y(), 1.0);
  EXPECT_DOUBLE_EQ(tr->velocity(2.0).x(), 0.0);
  EXPECT_DOUBLE_EQ(tr->position(10).x(), 1.0);  // held at the last point
  EXPECT_DOUBLE_EQ(tr->position(10).y(), 2.0);
  EXPECT_EQ(tr->velocity(10).norm(), 0.0);
}

TEST_F(CsvTrajectoryTest, NoHeaderCrlfBlankLinesAndComments) {
  auto tr = load_csv_trajectory(
      write("ok.csv", "# recorded path\r\n0, 0, 0\r\n\r\n2, 0, 1\r\n4 ,-2, 1\r\n"));
  EXPECT_DOUBLE_EQ(tr->duration(), 4.0);
  EXPECT_DOUBLE_EQ(tr->initial_heading(), std::numbers::pi / 2);  // first segment goes +y
  EXPECT_DOUBLE_EQ(tr->position(3).x(), -1.0);
  EXPECT_DOUBLE_EQ(tr->position(3).y(), 1.0);
}

TEST_F(CsvTrajectoryTest, ThroughTheFactoryWithARelativePath) {
  write("path.csv", "0,0,0\n1,0.5,0\n");
  auto tr = make_trajectory("csv:path.csv", {}, dir_);
  EXPECT_DOUBLE_EQ(tr->position(0.5).x(), 0.25);
  EXPECT_THROW(make_trajectory("csv:path.csv", {{"speed", 1.0}}, dir_), std::runtime_error);
  EXPECT_THROW(make_trajectory("csv:", {}, dir_), std::runtime_error);
}

TEST_F(CsvTrajectoryTest, BadRowsNameFileAndLine) {
  EXPECT_NE(error_of("t,x,y\n0,0,0\n1,2\n", 3).find("3 fields"), std::string::npos);
  EXPECT_NE(error_of("0,0,0\n1,2,3,4\n", 2).find("got 4"), std::string::npos);
  EXPECT_NE(error_of("0,0,0\n1,abc,0\n", 2).find("'abc'"), std::string::npos);
  EXPECT_NE(error_of("0,0,0\n1,,0\n", 2).find("x: expected a number"), std::string::npos);
  EXPECT_NE(error_of("0,0,0\n1,0,nan\n", 2).find("finite"), std::string::npos);
  EXPECT_NE(error_of("0,0,0\n1,inf,0\n", 2).find("finite"), std::string::npos);
  EXPECT_NE(error_of("0,0,0\n1,1,0\n1,2,0\n", 3).find("increase"), std::string::npos);
  EXPECT_NE(error_of("0,0,0\n2,1,0\n1,2,0\n", 3).find("increase"), std::string::npos);
  EXPECT_NE(error_of("-1,0,0\n", 1).find(">= 0"), std::string::npos);
  EXPECT_NE(error_of("time,x\n0,0,0\n", 1).find("header"), std::string::npos);
  EXPECT_NE(error_of("", 0).find("no data rows"), std::string::npos);
  EXPECT_NE(error_of("t,x,y\n\n", 0).find("no data rows"), std::string::npos);
}

TEST_F(CsvTrajectoryTest, MissingFileNamesIt) {
  try {
    load_csv_trajectory(dir_ / "nope.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nope.csv"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tracklab
