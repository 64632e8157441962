// --backend model through the session layer: scenario keys and --set reach its switches, the
// models come from the profile or --models FILE, bad keys are refused by name, and a run with
// seeded odometry noise writes a bit-identical log twice.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sim/experiment/scenario.hpp"
#include "sim/robot/model_backend.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/run_session.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab {
namespace {

Scenario scenario(const std::vector<std::string>& sets) {
  ScenarioOptions o;
  o.repo_root = TRACKLAB_SOURCE_DIR;
  return load_scenario({}, sets, o);
}

using tracklab::test::slurp;

TEST(SessionModelBackend, SetReachesTheSwitches) {
  const Scenario s = scenario({"backend=model", "model.accel_limits=true", "model.step=0.005"});
  std::unique_ptr<Backend> b = session::make_backend(s, {}, {});
  ASSERT_NE(dynamic_cast<ModelBackend*>(b.get()), nullptr);
  EXPECT_EQ(b->step_period(), 0.005);
  // The profile's 0.3 m/s^2 holds a 1 m/s step to a ramp: 0.3 m/s one second after the
  // profile's 0.22 s dead time (the free FOPDT would be at 1 - exp(-2) = 0.86 m/s).
  b->write({1.0, 0});
  b->advance(1.22);
  ASSERT_NE(b->ground_truth(), nullptr);
  EXPECT_NEAR(b->ground_truth()->twist().v, 0.3, 1e-9);
}

TEST(SessionModelBackend, ModelsFileIsThePlant) {
  test::TempDir dir;
  std::ofstream(dir / "models.yaml") << "linear: {k: 1, tau: 0.4, t0: 0.5}\n"
                                        "angular: {k: 1, tau: 0.1, t0: 0.3}\n";
  session::BackendOptions o;
  o.models = dir / "models.yaml";
  std::unique_ptr<Backend> b = session::make_backend(scenario({"backend=model"}), {}, o);
  b->write({0.2, 0});
  b->advance(0.5);  // the file's 0.5 s dead time, not the profile's 0.22 s
  EXPECT_EQ(b->ground_truth()->twist().v, 0.0);
  b->advance(0.4);  // t0 + tau
  EXPECT_NEAR(b->ground_truth()->twist().v, 0.2 * (1 - std::exp(-1.0)), 1e-12);
}

TEST(SessionModelBackend, BadKeysAreRefusedByName) {
  try {
    scenario({"backend=model", "model.report=yes"});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("model.report: expected true or false"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(scenario({"model.odometry_noise=-1"}), std::runtime_error);
  EXPECT_THROW(scenario({"model.seed=1.5"}), std::runtime_error);
  EXPECT_THROW(scenario({"model.colour=red"}), std::runtime_error);
  try {
    session::make_backend(scenario({"backend=model", "robot.mass_scale=2"}), {}, {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("robot.mass_scale"), std::string::npos) << e.what();
  }
  // report_period 0.1 s is not a whole number of 0.03 s steps.
  EXPECT_THROW(session::make_backend(
                   scenario({"backend=model", "model.report=true", "model.step=0.03"}), {}, {}),
               std::runtime_error);
}

TEST(SessionModelBackend, RunYamlKeepsTheSwitches) {
  const Scenario s = scenario({"backend=model", "model.quantise=true", "model.seed=42"});
  test::TempDir dir;
  std::ofstream(dir / "run.yaml") << to_yaml(s);
  ScenarioOptions o;
  o.repo_root = TRACKLAB_SOURCE_DIR;
  const Scenario back = load_scenario(dir / "run.yaml", {}, o);
  EXPECT_TRUE(back == s);
  EXPECT_TRUE(back.model.quantise);
  EXPECT_EQ(back.model.seed, 42u);
}

TEST(SessionModelBackend, NoisyRunsAreBitIdenticalForASeed) {
  auto run = [](const std::filesystem::path& out, const char* seed) {
    session::PreparedRun r = session::prepare_run(
        scenario({"backend=model", "controller.name=lacr", "trajectory.name=square", "duration=8",
                  "model.report=true", "model.quantise=true", "model.accel_limits=true",
                  "model.odometry_noise=0.01", std::string("model.seed=") + seed}),
        std::nullopt);
    const auto outcomes = session::execute_runs({&r}, {out});
    EXPECT_EQ(outcomes.at(0).status, RunStatus::complete);
    return slurp(out / "log.csv");
  };
  test::TempDir dir;
  const std::string a = run(dir / "a", "3"), b = run(dir / "b", "3"), c = run(dir / "c", "4");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

}  // namespace
}  // namespace tracklab
