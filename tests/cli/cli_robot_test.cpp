// `tracklab robot init` and `robot check` as a user runs them on the second robot's URDF, the
// other commands taking it by robot.profile, and a published xacro file refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "sim/robot/profile.hpp"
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

const fs::path kBurger = fs::path(TRACKLAB_SOURCE_DIR) / "robots/burger";

TEST(CliRobot, InitReadsTheWheelsAndCheckReportsTheStance) {
  TempDir tmp("tracklab_cli_robot");
  const fs::path out = tmp / "profile.yaml";
  const Result init = tracklab("robot init " + (kBurger / "burger.urdf").string() + " --out " +
                               out.string() + " --top-speed 0.2");
  ASSERT_EQ(init.rc, 0) << init.output;
  // The geometry written in burger.urdf: wheels of 0.033 m at y = +-0.080 m.
  const tracklab::RobotProfile p = tracklab::load_profile(out);
  EXPECT_EQ(p.left_wheel_joint, "wheel_left_joint");
  EXPECT_EQ(p.right_wheel_joint, "wheel_right_joint");
  EXPECT_DOUBLE_EQ(p.firmware.wheel_radius_left, 0.033);
  EXPECT_DOUBLE_EQ(p.firmware.wheel_radius_right, 0.033);
  EXPECT_NEAR(p.firmware.wheel_separation, 0.160, 1e-12);
  EXPECT_EQ(fs::canonical(p.urdf), fs::canonical(kBurger / "burger.urdf"));
  const std::string text = slurp(out);
  for (const char* mark : {"MEASURED", "DEFAULT", "FILL IN"})
    EXPECT_NE(text.find(mark), std::string::npos) << mark;
  // Refuses to overwrite.
  EXPECT_EQ(
      tracklab("robot init " + (kBurger / "burger.urdf").string() + " --out " + out.string()).rc,
      1);

  const Result check = tracklab("robot check " + out.string() + " --no-identify");
  ASSERT_EQ(check.rc, 0) << check.output;
  // Mass: 0.90 + 2 x 0.045 + 0.010 kg from the URDF; stands on both wheels and the ball caster.
  EXPECT_NE(check.output.find("mass       1 kg (URDF links summed), 1 kg in the simulation"),
            std::string::npos)
      << check.output;
  EXPECT_NE(check.output.find("stands on its wheels"), std::string::npos) << check.output;
  for (const char* link : {"caster_back_link", "wheel_left_link", "wheel_right_link"})
    EXPECT_NE(check.output.find(link), std::string::npos) << link << check.output;
  EXPECT_EQ(check.output.find("base_link,"), std::string::npos) << check.output;
}

TEST(CliRobot, ShippedBurgerChecksWithoutWarnings) {
  const Result check = tracklab("robot check " + (kBurger / "profile.yaml").string());
  ASSERT_EQ(check.rc, 0) << check.output;
  EXPECT_NE(check.output.find("models     identify"), std::string::npos) << check.output;
  EXPECT_EQ(check.output.find("warning"), std::string::npos) << check.output;
}

TEST(CliRobot, CheckWarnsWhereTheMotorCannotReachTheTopSpeed) {
  TempDir tmp("tracklab_cli_robot");
  std::string text = slurp(kBurger / "profile.yaml");
  text.replace(text.find("urdf: burger.urdf"), 17, "urdf: " + (kBurger / "burger.urdf").string());
  // 0.25 m/s: above the XL430's 0.21 m/s no-load rim speed at 12 V.
  text.replace(text.find("trans_vel_top: 0.19"), 19, "trans_vel_top: 0.25");
  std::ofstream(tmp / "fast.yaml") << text;
  const Result check = tracklab("robot check " + (tmp / "fast.yaml").string() + " --no-identify");
  ASSERT_EQ(check.rc, 0) << check.output;
  EXPECT_NE(check.output.find("warning: firmware.trans_vel_top"), std::string::npos)
      << check.output;
}

// The Burger's profile with `from` replaced by `to`, its URDF by absolute path, in `dir`.
fs::path burger_with(const fs::path& dir, const std::string& from, const std::string& to) {
  std::string text = slurp(kBurger / "profile.yaml");
  text.replace(text.find("urdf: burger.urdf"), 17, "urdf: " + (kBurger / "burger.urdf").string());
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const fs::path file = dir / "edited.yaml";
  std::ofstream(file) << text;
  return file;
}

// A gripping caster (mu 0.9 where the shipped profile has Gazebo's 0.1) drags the robot off its
// odometry at every corner of the closed-loop lap, while the straight drive and the turn on the
// spot, each on its own, stay within their bounds: only the lap sees it. The shipped profiles
// stray about a millimetre, far inside the 2 % of the path the check allows.
TEST(CliRobot, TheLapFindsADraggingCasterTheStraightAndTheTurnMiss) {
  TempDir tmp("tracklab_cli_robot");
  const fs::path p = burger_with(tmp.path(), "caster_back_link: {friction: 0.1",
                                 "caster_back_link: {friction: 0.9");
  const Result check = tracklab("robot check " + p.string() + " --no-identify");
  ASSERT_EQ(check.rc, 0) << check.output;
  EXPECT_NE(check.output.find("warning: on the lap the robot strayed"), std::string::npos)
      << check.output;
  EXPECT_EQ(check.output.find("warning: turning on the spot"), std::string::npos) << check.output;
  EXPECT_EQ(check.output.find("warning: on a straight drive"), std::string::npos) << check.output;
  const Result pioneer = tracklab(
      "robot check " + (fs::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/profile.yaml").string() +
      " --no-identify");
  ASSERT_EQ(pioneer.rc, 0) << pioneer.output;
  EXPECT_NE(pioneer.output.find("lap        a 1 m square"), std::string::npos) << pioneer.output;
  EXPECT_EQ(pioneer.output.find("warning"), std::string::npos) << pioneer.output;
}

// Accelerations the tyres cannot transmit: the Burger's 0.5 m/s^2 against a tyre of mu 0.05 on
// the 0.9 floor, 0.9 x 0.05 x 9.81 = 0.44 m/s^2 at most.
TEST(CliRobot, CheckWarnsOfAccelerationsBeyondTheTyresGrip) {
  TempDir tmp("tracklab_cli_robot");
  const fs::path p = burger_with(tmp.path(), "caster_back_link: {friction: 0.1, restitution: 0.0}",
                                 "caster_back_link: {friction: 0.1, restitution: 0.0}\n"
                                 "  wheel_left_link: {friction: 0.05}\n"
                                 "  wheel_right_link: {friction: 0.05}");
  const Result check = tracklab("robot check " + p.string() + " --no-identify");
  ASSERT_EQ(check.rc, 0) << check.output;
  EXPECT_NE(check.output.find("warning: firmware.trans_accel asks the tyres for 0.5"),
            std::string::npos)
      << check.output;
  EXPECT_NE(check.output.find("gives at most 0.44"), std::string::npos) << check.output;
  // rot_accel 3 rad/s^2 x 0.08 m = 0.24 m/s^2 at the rim: within the grip, no warning.
  EXPECT_EQ(check.output.find("warning: firmware.rot_accel"), std::string::npos) << check.output;
}

// The rotor's inertia given at the wheel instead of the motor shaft (the comment's 3.3e-3):
// 2 x 3.3e-3 x 258.5^2 / 0.033^2 = 4e5 kg of rotor at the rims, against a 1 kg robot.
TEST(CliRobot, CheckWarnsOfARotorInertiaThatDwarfsTheRobot) {
  TempDir tmp("tracklab_cli_robot");
  const fs::path p = burger_with(tmp.path(), "rotor_inertia: 5.0e-8", "rotor_inertia: 3.3e-3");
  const Result check = tracklab("robot check " + p.string() + " --no-identify --lap-side 0.5");
  EXPECT_NE(check.output.find("warning: the gearbox makes the rotors weigh like"),
            std::string::npos)
      << check.output;
}

TEST(CliRobot, XacroIsRefusedWithHowToExpandIt) {
  TempDir tmp("tracklab_cli_robot");
  std::ofstream(tmp / "robot.urdf.xacro")
      << "<?xml version=\"1.0\"?>\n<robot name=\"r\" xmlns:xacro=\"http://ros.org/wiki/xacro\">\n"
         "<xacro:property name=\"r\" value=\"0.1\"/>\n<link name=\"base\"/></robot>\n";
  const Result r = tracklab("robot init " + (tmp / "robot.urdf.xacro").string() + " --out " +
                            (tmp / "p.yaml").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("tracklab: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xacro robot.urdf.xacro > robot.urdf"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tmp / "p.yaml"));
}

TEST(CliRobot, RunRecordsAVideoAndIdentifyTakesTheScenarioRobot) {
  TempDir tmp("tracklab_cli_robot");
  const std::string robot = " --set robot.profile=" + (kBurger / "profile.yaml").string();
  const Result run = tracklab("run" + robot +
                              " --trajectory square --set trajectory.size=1 "
                              "--set trajectory.speed=0.1 --duration 2 --no-plots --resolution "
                              "320x240 --fps 10 --video " +
                              (tmp / "burger.mp4").string() + " --out " + (tmp / "run").string());
  ASSERT_EQ(run.rc, 0) << run.output;
  const std::string mp4 = slurp(tmp / "burger.mp4");
  EXPECT_GT(mp4.size(), 1000u);
  EXPECT_EQ(mp4.substr(4, 4), "ftyp");
  EXPECT_NE(slurp(tmp / "run/run.yaml").find("burger.urdf"), std::string::npos);
  const Result id = tracklab("identify" + robot + " --v-step 0.1 --w-step 1.0");
  ASSERT_EQ(id.rc, 0) << id.output;
  EXPECT_NE(id.output.find("sim:burger"), std::string::npos) << id.output;
}

}  // namespace
