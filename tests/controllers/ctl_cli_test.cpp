// `tracklab controllers` through CLI11, its output captured.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "sim/cli/commands.hpp"
#include "sim/experiment/controller_plugin.hpp"

namespace tracklab {
namespace {

std::string run(std::vector<std::string> args) {
  CLI::App app{"tracklab"};
  cli::add_controllers_command(app);
  std::vector<const char*> argv{"tracklab"};
  for (auto& a : args) argv.push_back(a.c_str());
  std::ostringstream captured;
  auto* old = std::cout.rdbuf(captured.rdbuf());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (...) {
    std::cout.rdbuf(old);
    throw;
  }
  std::cout.rdbuf(old);
  return captured.str();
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
  unsetenv("TRACKLAB_PLUGIN_PATH");
  const std::string out = run({"controllers"});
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
  unsetenv("TRACKLAB_PLUGIN_PATH");
  const std::string out = run({"controllers", "pi"});
  EXPECT_NE(out.find("pi - "), std::string::npos);
  EXPECT_NE(out.find("kp_v"), std::string::npos);
  EXPECT_EQ(out.find("lacr -"), std::string::npos);
  EXPECT_THROW(run({"controllers", "nope"}), ControllerError);
}

}  // namespace
}  // namespace tracklab
