// `tracklab controllers`, run as a user runs it.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "tests/support/command.hpp"

namespace tracklab {
namespace {

// The command's output with the built-in plugins only (TRACKLAB_PLUGIN_PATH cleared).
test::Result run(const std::string& args) {
  return test::run_command(TRACKLAB_EXE, args, "env -u TRACKLAB_PLUGIN_PATH ");
}

// Whether a line of `out` starts with `fields`, split on runs of spaces (columns are padded to
// the widest entry of their table, so the spacing is not fixed).
bool has_row(const std::string& out, const std::vector<std::string>& fields) {
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::vector<std::string> got;
    for (std::string w; got.size() < fields.size() && words >> w;) got.push_back(w);
    if (got == fields) return true;
  }
  return false;
}

TEST(ControllersCommand, ListsTheBuiltInsWithParametersDefaultsRangesAndUnits) {
  const test::Result r = run("controllers");
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string& out = r.output;
  for (const char* s : {"lacr - ", "lacr-kinematic - ", "pi - ", "libtracklab_lacr.so", "parameter",
                        "default", "range", "unit"})
    EXPECT_NE(out.find(s), std::string::npos) << s << " missing in:\n" << out;
  // One row each, checked field by field: name, default, range, unit.
  EXPECT_TRUE(has_row(out, {"t0_w", "0.32", "(0,", "100]", "s"})) << out;
  // A choice shows its default by name and its choices as the range.
  EXPECT_TRUE(has_row(out, {"rule", "zn", "zn|simc|explicit"})) << out;
  EXPECT_EQ(out.find("faulty"), std::string::npos);  // test plugins live elsewhere
}

TEST(ControllersCommand, ShowsOneByNameAndFailsClearlyOnAMissingOne) {
  const test::Result r = run("controllers pi");
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string& out = r.output;
  EXPECT_NE(out.find("pi - "), std::string::npos);
  EXPECT_NE(out.find("kp_v"), std::string::npos);
  EXPECT_EQ(out.find("lacr -"), std::string::npos);
  const test::Result missing = run("controllers nope");
  EXPECT_EQ(missing.rc, 1);
  EXPECT_NE(missing.output.find("tracklab: error: controller 'nope'"), std::string::npos)
      << missing.output;
}

}  // namespace
}  // namespace tracklab
