// `tracklab run --backend model` as a user runs it: the switches from --set land in run.yaml and
// replay bit for bit, a bad switch is refused by name, and lacr's options are documented.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/cli.hpp"
#include "tests/support/command.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::test::Result;
using tracklab::test::run_command;
using tracklab::test::slurp;
using tracklab::test::TempDir;

namespace {

using tracklab::test::tracklab;  // in here: a global one would clash with namespace tracklab

const std::string kSquare = (fs::path(TRACKLAB_SOURCE_DIR) / "worlds/paper-square.yaml").string();

TEST(CliModel, SwitchesReachRunYamlAndReplayBitForBit) {
  TempDir tmp("tracklab_cli_model");
  const Result a = tracklab("run --config " + kSquare +
                            " --backend model --duration 5 --no-plots"
                            " --set model.accel_limits=true --set model.report=true"
                            " --set model.odometry_noise=0.01 --set model.seed=9 --out " +
                            (tmp / "a").string());
  ASSERT_EQ(a.rc, 0) << a.output;
  const std::string yaml = slurp(tmp / "a/run.yaml");
  EXPECT_NE(yaml.find("backend: model"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("accel_limits: true"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("seed: 9"), std::string::npos) << yaml;
  const Result b = tracklab("run --config " + (tmp / "a/run.yaml").string() + " --no-plots --out " +
                            (tmp / "b").string());
  ASSERT_EQ(b.rc, 0) << b.output;
  EXPECT_EQ(slurp(tmp / "a/log.csv"), slurp(tmp / "b/log.csv"));
  EXPECT_FALSE(slurp(tmp / "a/log.csv").empty());
}

TEST(CliModel, BadSwitchIsRefusedByName) {
  TempDir tmp("tracklab_cli_model");
  const Result r = tracklab("run --config " + kSquare + " --backend model --set model.report=on" +
                            " --no-plots --out " + (tmp / "x").string());
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("tracklab: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("model.report: expected true or false, got 'on'"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(tmp / "x/log.csv"));
}

TEST(CliModel, ControllersDocumentsLacrsOptions) {
  const Result r = tracklab("controllers lacr");
  ASSERT_EQ(r.rc, 0) << r.output;
  for (const char* p : {"accel_estimate", "accel_filter_tau", "rate_limit", "accel_v", "accel_w"})
    EXPECT_NE(r.output.find(p), std::string::npos) << p << "\n" << r.output;
}

}  // namespace
