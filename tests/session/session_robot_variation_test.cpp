// make_backend builds the scenario's robot: profile overrides and body variation reach the
// Bullet robot; a real robot (arcos) refuses to be varied, naming the keys.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "sim/experiment/scenario.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/session/backends.hpp"

namespace tracklab {
namespace {

Scenario scenario(const std::vector<std::string>& sets) {
  ScenarioOptions o;
  o.repo_root = TRACKLAB_SOURCE_DIR;
  return load_scenario({}, sets, o);
}

TEST(SessionRobotVariation, SimBackendGetsTheScenariosRobot) {
  const Scenario s = scenario({"robot.mass_scale=1.5", "robot.payload.mass=2",
                               "robot.firmware.wheel_radius_left=0.1",
                               "robot.motor.battery_voltage=11", "robot.wheel_radius_scale=1.01"});
  std::unique_ptr<Backend> b = session::make_backend(s, {}, {});
  auto* sim = dynamic_cast<SimBackend*>(b.get());
  ASSERT_NE(sim, nullptr);
  // 9 kg Pioneer (URDF) x 1.5 + 2 kg payload.
  EXPECT_NEAR(sim->robot().body().mass(), 9.0 * 1.5 + 2, 1e-12);
  EXPECT_EQ(sim->robot().firmware().params().wheel_radius_left, 0.1);
  EXPECT_EQ(sim->robot().profile().motor.battery_voltage, 11);
  EXPECT_NEAR(sim->robot().wheel_radius_left(), 0.0975 * 1.01, 1e-15);
  EXPECT_NEAR(sim->read().battery, 11, 1e-12);
}

TEST(SessionRobotVariation, ArcosRefusesRobotVariation) {
  Scenario s = scenario({"backend=arcos", "robot.payload.mass=2", "robot.firmware.kp=3"});
  try {
    session::make_backend(s, {}, {});
    ADD_FAILURE() << "arcos accepted a varied robot";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    for (const char* needle : {"--set robot.firmware.kp=3", "robot.firmware.kp, robot.payload.mass",
                               "real robot", "--backend sim"})
      EXPECT_NE(msg.find(needle), std::string::npos) << needle << " not in " << msg;
  }
}

// The registry's capabilities are what its backends do: a simulated kind's robot reports ground
// truth exactly when the kind says so, and an unknown name lists the known ones.
TEST(BackendRegistry, EachSimulatedKindHasTheGroundTruthItClaims) {
  int simulated = 0;
  for (const session::BackendKind& kind : session::backend_kinds()) {
    EXPECT_EQ(&session::backend_kind(kind.name), &kind);
    if (!kind.simulated) {
      EXPECT_TRUE(kind.real_robot) << kind.name;  // neither simulated nor real: nothing runs
      continue;
    }
    ++simulated;
    const Scenario s = load_scenario("", {std::string("backend=") + kind.name});
    const std::unique_ptr<Backend> b = session::make_backend(s, {}, {});
    EXPECT_EQ(b->ground_truth() != nullptr, kind.ground_truth) << kind.name;
  }
  EXPECT_EQ(simulated, 2);  // sim and model
  try {
    session::backend_kind("simm");
    FAIL() << "an unknown backend was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(
        std::string(e.what()).find("unknown backend 'simm' (expected one of sim, model, arcos)"),
        std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tracklab
