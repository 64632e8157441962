// Robot variation as scenario keys: robot.<section>.<key> profile overrides, mass and inertia
// scales, payload and true wheel radius; their checks, their origins in errors, and run.yaml.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/experiment/scenario.hpp"
#include "sim/robot/profile.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab {
namespace {

namespace fs = std::filesystem;

// Against the real repository: overrides are checked against the shipped Pioneer profile.
class RobotVariation : public ::testing::Test {
 protected:
  void SetUp() override { options_.repo_root = TRACKLAB_SOURCE_DIR; }
  fs::path write(const std::string& name, const std::string& text) {
    fs::path p = tmp_.path() / name;
    std::ofstream(p) << text;
    return p;
  }
  Scenario load(const std::vector<std::string>& sets, const fs::path& file = {}) {
    return load_scenario(file, sets, options_);
  }
  // The message of the error loading (file, overrides) throws; must contain every `needle`.
  std::string error_of(const fs::path& file, const std::vector<std::string>& sets,
                       const std::vector<std::string>& needles) {
    try {
      load_scenario(file, sets, options_);
    } catch (const std::runtime_error& e) {
      std::string msg = e.what();
      for (const std::string& n : needles)
        EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
      return msg;
    }
    ADD_FAILURE() << "no error";
    return {};
  }
  test::TempDir tmp_{"tracklab_robot_variation"};
  ScenarioOptions options_;
};

TEST_F(RobotVariation, DefaultsChangeNothing) {
  const Scenario s = load({});
  EXPECT_TRUE(s.robot.profile_overrides.empty());
  EXPECT_EQ(s.robot.mass_scale, 1);
  EXPECT_EQ(s.robot.inertia_scale, 1);
  EXPECT_EQ(s.robot.wheel_radius_scale, 1);
  EXPECT_EQ(s.robot.payload.mass, 0);
  EXPECT_TRUE(robot_variation_keys(s).empty());
  // The scenario's profile is the file's: 12 V pack, 97.5 mm believed radius (profile.yaml).
  const RobotProfile p = load_robot_profile(s);
  EXPECT_EQ(p.motor.battery_voltage, 12.0);
  EXPECT_EQ(p.firmware.wheel_radius_left, 0.0975);
  EXPECT_EQ(p.urdf, s.robot.urdf);
}

TEST_F(RobotVariation, SetOverridesReachTheProfile) {
  const Scenario s = load({"robot.firmware.wheel_radius_left=0.1", "robot.motor.battery_voltage=11",
                           "robot.models.angular.t0=0.4", "robot.firmware.rot_latency=0.1"});
  EXPECT_EQ(s.robot.profile_overrides.size(), 4u);
  EXPECT_EQ(s.robot.profile_overrides.at("firmware.wheel_radius_left"), 0.1);
  const RobotProfile p = load_robot_profile(s);
  EXPECT_EQ(p.firmware.wheel_radius_left, 0.1);
  EXPECT_EQ(p.firmware.wheel_radius_right, 0.0975);  // untouched
  EXPECT_EQ(p.firmware.rot_latency, 0.1);
  EXPECT_EQ(p.angular.t0, 0.4);
  // The pack's voltage drives the motor and is what the firmware reports.
  EXPECT_EQ(p.motor.battery_voltage, 11);
  EXPECT_EQ(p.firmware.battery_voltage, 11);
  EXPECT_EQ(
      robot_variation_keys(s),
      (std::vector<std::string>{"robot.firmware.rot_latency", "robot.firmware.wheel_radius_left",
                                "robot.models.angular.t0", "robot.motor.battery_voltage"}));
}

TEST_F(RobotVariation, FileSpellsTheSameKeysNested) {
  const fs::path f = write("s.yaml",
                           "robot:\n"
                           "  mass_scale: 1.1\n"
                           "  payload: {mass: 2.5, x: 0.1, z: 0.2}\n"
                           "  motor:\n"
                           "    battery_voltage: 11.5\n"
                           "  firmware: {trans_latency: 0.08}\n");
  const Scenario from_file = load({}, f);
  const Scenario from_set =
      load({"robot.mass_scale=1.1", "robot.payload.mass=2.5", "robot.payload.x=0.1",
            "robot.payload.z=0.2", "robot.motor.battery_voltage=11.5",
            "robot.firmware.trans_latency=0.08"});
  EXPECT_TRUE(from_file == from_set);
  EXPECT_EQ(from_file.robot.payload.mass, 2.5);
  EXPECT_EQ(from_file.robot.payload.y, 0);
  EXPECT_EQ(from_file.origin("robot.motor.battery_voltage"), f.string() + ":5");
  // A --set wins over the file, as for every key.
  EXPECT_EQ(load({"robot.motor.battery_voltage=10"}, f)
                .robot.profile_overrides.at("motor.battery_voltage"),
            10);
}

TEST_F(RobotVariation, RunYamlRoundTripsBitForBit) {
  // Values with no short decimal form: the replay must get the same doubles back.
  const Scenario s =
      load({"robot.firmware.wheel_radius_left=0.09945000000000001",
            "robot.firmware.wheel_radius_right=0.0995", "robot.motor.battery_voltage=11.3",
            "robot.models.linear.tau=0.55", "robot.mass_scale=1.0333333333333334",
            "robot.inertia_scale=0.9", "robot.payload.mass=3", "robot.payload.x=-0.05",
            "robot.payload.y=0.01", "robot.payload.z=0.12", "robot.wheel_radius_scale=1.01",
            "world.floor_friction=0.55"});
  const std::string yaml = to_yaml(s);
  const fs::path run = write("run.yaml", yaml);
  const Scenario back = load({}, run);
  EXPECT_TRUE(back == s) << yaml;
  EXPECT_EQ(back.robot.profile_overrides, s.robot.profile_overrides);
  EXPECT_EQ(back.robot.mass_scale, 1.0333333333333334);
  EXPECT_EQ(to_yaml(back), yaml);
  // Written in the same spelling a file uses, nested by section.
  EXPECT_NE(yaml.find("  firmware:\n    wheel_radius_left: 0.09945000000000001\n"),
            std::string::npos)
      << yaml;
  EXPECT_NE(yaml.find("  models:\n    linear:\n      tau: 0.55\n"), std::string::npos) << yaml;
  // operator== sees each robot field.
  for (const char* set : {"robot.mass_scale=1.2", "robot.inertia_scale=1.2", "robot.payload.mass=1",
                          "robot.payload.x=1", "robot.payload.y=1", "robot.payload.z=1",
                          "robot.wheel_radius_scale=1.2", "robot.firmware.kp=3"})
    EXPECT_FALSE(load({set}) == load({})) << set;
}

TEST_F(RobotVariation, UnknownKeysAreNamedWithTheNearestValidOnes) {
  // A misspelt profile key lists the keys of its section.
  error_of({}, {"robot.firmware.wheel_radius=0.1"},
           {"--set robot.firmware.wheel_radius=0.1", "robot.firmware.wheel_radius:",
            "wheel_radius_left", "wheel_radius_right", "trans_latency"});
  // An unknown section lists the sections.
  error_of({}, {"robot.models.lateral.k=1"}, {"robot.models.lateral.k", "models.linear"});
  // Body keys: the nearest valid key.
  error_of({}, {"robot.mass_scal=2"},
           {"--set robot.mass_scal=2", "unknown key", "did you mean robot.mass_scale?"});
  error_of({}, {"robot.payload.m=2"}, {"robot.payload.m", "did you mean robot.payload.x?"});
  // robot.profile is the file; its keys are one level up.
  error_of({}, {"robot.profile.firmware.kp=3"}, {"robot.profile.firmware.kp", "robot.firmware.kp"});
  // In a file, the line.
  const fs::path f = write("bad.yaml", "T: 0.1\nrobot:\n  firmware:\n    kpp: 3\n");
  error_of(f, {}, {f.string() + ":4", "robot.firmware.kpp", "kp, ki, kd"});
}

TEST_F(RobotVariation, BadValuesAreRefusedNamingTheKey) {
  error_of({}, {"robot.mass_scale=0"}, {"robot.mass_scale", "> 0"});
  error_of({}, {"robot.inertia_scale=-1"}, {"robot.inertia_scale", "> 0"});
  error_of({}, {"robot.wheel_radius_scale=nan"}, {"robot.wheel_radius_scale", "finite"});
  error_of({}, {"robot.payload.mass=-0.5"}, {"robot.payload.mass", ">= 0 kg"});
  error_of({}, {"robot.payload.x=near"}, {"robot.payload.x", "expected a number"});
  // Profile keys get the profile file's own ranges.
  error_of({}, {"robot.motor.battery_voltage=0"},
           {"--set robot.motor.battery_voltage=0", "robot.motor.battery_voltage", "positive", "V"});
  error_of({}, {"robot.firmware.max_duty=1.5"}, {"robot.firmware.max_duty", "(0, 1]"});
  error_of({}, {"robot.firmware.trans_latency=-0.01"},
           {"robot.firmware.trans_latency", "non-negative"});
  error_of({}, {"robot.firmware.kp=inf"}, {"robot.firmware.kp", "finite"});
  // And its consistency, once every override is in, blaming the key it names.
  error_of({}, {"robot.firmware.wheel_radius_left=0.1", "robot.firmware.trans_vel_max=1.5"},
           {"--set robot.firmware.trans_vel_max=1.5", "trans_vel_top"});
  error_of({}, {"robot.firmware.report_period=0.0123"},
           {"robot.firmware.report_period", "whole number of servo periods"});
  // ... so raising a limit and its ceiling together is fine in either order.
  EXPECT_NO_THROW(load({"robot.firmware.trans_vel_max=1.5", "robot.firmware.trans_vel_top=2"}));
}

TEST_F(RobotVariation, EveryProfileNumberIsAScenarioKey) {
  // Each numeric key of the profile set to the first of a few values its plausible range takes
  // (0.5 fits most; the battery has a 1 V floor, a rotor's inertia is small). Keys bound to a
  // partner move with it (a maximum with its ceiling, the stall duty with the PWM limit);
  // servo_rate and report_period must stay a whole number apart.
  const std::vector<std::string> keys = profile_number_keys();
  ASSERT_EQ(keys.size(),
            42u);  // motor 8, firmware 24, models 2 x 3, physics 4 (robots/pioneer3dx/profile.yaml)
  const std::map<std::string, std::string> partner = {
      {"firmware.max_duty", "firmware.stall_duty"},
      {"firmware.trans_vel_top", "firmware.trans_vel_max"},
      {"firmware.rot_vel_top", "firmware.rot_vel_max"}};
  for (const std::string& key : keys) {
    if (key == "firmware.servo_rate" || key == "firmware.report_period") continue;
    std::string v;  // the first candidate its range takes
    for (const char* candidate : {"0.5", "1", "2", "0.01", "1e-4", "1e-6", "1000"}) {
      RobotProfile probe;
      try {
        set_profile_number(probe, key, std::stod(candidate));
      } catch (const std::invalid_argument&) {
        continue;
      }
      v = candidate;
      break;
    }
    ASSERT_FALSE(v.empty()) << key << ": none of the candidates is in its range";
    const double value = std::stod(v);
    std::vector<std::string> sets{"robot." + key + "=" + v};
    if (partner.contains(key)) sets.push_back("robot." + partner.at(key) + "=" + v);
    Scenario s;
    ASSERT_NO_THROW(s = load(sets)) << sets.front();
    EXPECT_EQ(s.robot.profile_overrides.at(key), value) << key;
  }
  // The two that must agree, moved together: 100 Hz servo, 0.05 s report = 5 servo periods.
  EXPECT_NO_THROW(load({"robot.firmware.servo_rate=100", "robot.firmware.report_period=0.05"}));
}

}  // namespace
}  // namespace tracklab
