// Scenario files: defaults, overrides, errors that name the key and line, and the round trip that
// makes run.yaml replay bit for bit.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "sim/experiment/scenario.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab {
namespace {

namespace fs = std::filesystem;

// A fake repository (robots/pioneer3dx/...) in a temp folder, so path resolution is checked
// without depending on the real robot's files.
class ScenarioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(root_ / "robots/pioneer3dx");
    fs::create_directories(root_ / "worlds");
    touch(root_ / "robots/pioneer3dx/pioneer3dx.urdf");
    touch(root_ / "robots/pioneer3dx/profile.yaml");
    options_.repo_root = root_;
  }
  static void touch(const fs::path& p) { std::ofstream(p) << "\n"; }
  fs::path write(const std::string& name, const std::string& text) {
    fs::path p = root_ / name;
    std::ofstream(p) << text;
    return p;
  }
  // The message of the error loading (file, overrides) throws; must contain every `needle`.
  std::string error_of(const fs::path& file, const std::vector<std::string>& overrides,
                       const std::vector<std::string>& needles) {
    try {
      load_scenario(file, overrides, options_);
    } catch (const std::runtime_error& e) {
      std::string msg = e.what();
      for (const std::string& n : needles)
        EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
      return msg;
    }
    ADD_FAILURE() << "no error";
    return {};
  }
  test::TempDir tmp_{"tracklab_scenario"};
  fs::path root_ = tmp_.path();
  ScenarioOptions options_;
};

TEST_F(ScenarioTest, DefaultsWithoutAFile) {
  Scenario s = load_scenario({}, {}, options_);
  EXPECT_EQ(s.robot.urdf, root_ / "robots/pioneer3dx/pioneer3dx.urdf");
  EXPECT_EQ(s.robot.profile, root_ / "robots/pioneer3dx/profile.yaml");
  EXPECT_EQ(s.trajectory.name, "square");
  EXPECT_EQ(s.trajectory.params.at("size"), 4.0);
  EXPECT_EQ(s.trajectory.params.at("speed"), 0.3);
  EXPECT_EQ(s.duration, 4 * 4.0 / 0.3);  // one lap of the square, computed the same way
  EXPECT_EQ(s.T, 0.1);
  EXPECT_EQ(s.controller.name, "lacr");
  EXPECT_TRUE(s.controller.params.empty());
  EXPECT_EQ(s.pose_source, PoseSource::odometry);
  EXPECT_EQ(s.initial_offset.x, 0.0);
  EXPECT_EQ(s.initial_offset.theta, 0.0);
  EXPECT_EQ(s.backend, "sim");
  EXPECT_EQ(s.world.floor_friction, 0.8);
  EXPECT_EQ(s.origin("T"), "default");
}

TEST_F(ScenarioTest, LoadsAFileWithPathsRelativeToIt) {
  fs::create_directories(root_ / "worlds/myrobot");
  touch(root_ / "worlds/myrobot/r.urdf");
  fs::path f = write("worlds/s.yaml",
                     "robot:\n"
                     "  urdf: myrobot/r.urdf\n"                     // beside the scenario
                     "  profile: robots/pioneer3dx/profile.yaml\n"  // from the repository
                     "trajectory: {name: circle, size: 2, speed: 0.5}\n"
                     "controller:\n  name: pi\n  rule: simc\n  kp_v: 1.5\n"
                     "T: 0.05\n"
                     "pose_source: truth\n"
                     "initial_offset: {x: 0.5, y: -0.25, theta: 0.5235987755982988}\n"
                     "world: {floor_friction: 0.3}\n");
  Scenario s = load_scenario(f, {}, options_);
  EXPECT_EQ(s.robot.urdf, root_ / "worlds/myrobot/r.urdf");
  EXPECT_EQ(s.robot.profile, root_ / "robots/pioneer3dx/profile.yaml");
  EXPECT_EQ(s.trajectory.name, "circle");
  EXPECT_EQ(s.trajectory.params.at("size"), 2.0);
  EXPECT_EQ(s.duration, 2 * std::numbers::pi * 2.0 / 0.5);
  EXPECT_EQ(s.controller.name, "pi");
  EXPECT_EQ(s.controller.params.at("rule"), "simc");
  EXPECT_EQ(s.controller.params.at("kp_v"), "1.5");
  EXPECT_EQ(s.T, 0.05);
  EXPECT_EQ(s.pose_source, PoseSource::truth);
  EXPECT_EQ(s.initial_offset.y, -0.25);
  EXPECT_EQ(s.initial_offset.theta, std::numbers::pi / 6);
  EXPECT_EQ(s.world.floor_friction, 0.3);
  EXPECT_EQ(s.origin("T"), f.string() + ":9");
  EXPECT_EQ(s.origin("controller.kp_v"), f.string() + ":8");
}

TEST_F(ScenarioTest, SetOverridesAnyKeyAndAddsControllerParameters) {
  fs::path f = write("s.yaml", "T: 0.2\ntrajectory:\n  name: square\ncontroller: {name: lacr}\n");
  Scenario s = load_scenario(
      f,
      {"T=0.05", "controller.k_x=0.7", "trajectory.name=line", "trajectory.size=6", "duration=12.5",
       "pose_source=truth", "initial_offset.theta=-0.5", "controller.k_x=0.8"},
      options_);
  EXPECT_EQ(s.T, 0.05);
  EXPECT_EQ(s.controller.params.at("k_x"), "0.8");  // the last --set wins
  EXPECT_EQ(s.trajectory.name, "line");
  EXPECT_EQ(s.trajectory.params.at("size"), 6.0);
  EXPECT_EQ(s.trajectory.params.at("speed"), 0.3);
  EXPECT_EQ(s.duration, 12.5);
  EXPECT_EQ(s.pose_source, PoseSource::truth);
  EXPECT_EQ(s.initial_offset.theta, -0.5);
  EXPECT_EQ(s.origin("T"), "--set T=0.05");
  // Without an explicit duration it follows the trajectory: the line's 6 m at 0.3 m/s.
  Scenario d = load_scenario(f, {"trajectory.name=line", "trajectory.size=6"}, options_);
  EXPECT_EQ(d.duration, 6.0 / 0.3);
}

TEST_F(ScenarioTest, UnknownKeysNameTheirFullPath) {
  fs::path f = write("s.yaml", "T: 0.1\nworld:\n  floor_friction: 0.5\n  gravity: 9.8\n");
  error_of(f, {}, {f.string() + ":4", "world.gravity", "unknown key"});
  error_of({}, {"robot.mass=3"}, {"--set robot.mass=3", "robot.mass", "unknown key"});
  error_of({}, {"trajectory.radius=3"}, {"trajectory.radius", "square", "size, speed"});
  error_of({}, {"trajectory.name=csv:none.csv"}, {"trajectory.name", "none.csv"});
  error_of({}, {"controller.gains.k_x=1"}, {"controller.gains.k_x", "flat"});
  error_of({}, {"T.x=1"}, {"T", "expected a value, got a map"});
  error_of({}, {"robot=foo"}, {"robot", "expected a map"});
  error_of({}, {"noequals"}, {"--set noequals", "KEY=VALUE"});
}

// Every number has a plausible range, checked when the scenario loads, before any robot moves:
// 1e308 as a payload drove the robot before failing, as an offset ran the whole duration, as a
// duration was accepted, as a trajectory size was blamed on the duration.
TEST_F(ScenarioTest, NumbersOutsideTheirPlausibleRangeAreRefusedAtLoad) {
  for (const char* key :
       {"initial_offset.x", "initial_offset.y", "initial_offset.theta", "robot.payload.mass",
        "robot.payload.z", "duration", "T", "trajectory.size", "trajectory.speed",
        "world.floor_friction", "robot.mass_scale"}) {
    const std::string set = std::string(key) + "=1e308";
    error_of({}, {set}, {"--set " + set, key, "(a plausible value)", "'1e308'"});
  }
  error_of({}, {"robot.payload.mass=-1"}, {"robot.payload.mass", ">= 0 kg and <= 1000 kg"});
  error_of({}, {"duration=0"}, {"duration", "expected a number > 0 s and <= "});
  // The ends of a range are plausible values.
  EXPECT_NO_THROW(
      load_scenario({}, {"robot.payload.mass=1000", "initial_offset.x=-1e4"}, options_));
}

TEST_F(ScenarioTest, WrongTypesNameKeyAndLine) {
  fs::path f = write("s.yaml", "# comment\ncontroller:\n  name: lacr\nT: fast\n");
  error_of(f, {}, {f.string() + ":4", "T", "expected a number", "'fast'"});
  fs::path g = write("g.yaml", "trajectory:\n  name: circle\n  speed: -0.3\n");
  error_of(g, {}, {g.string() + ":3", "trajectory.speed", "> 0"});
  fs::path h = write("h.yaml", "initial_offset: [1, 2, 3]\n");
  error_of(h, {}, {h.string() + ":1", "initial_offset", "list"});
  fs::path i = write("i.yaml", "T:\n");
  error_of(i, {}, {i.string() + ":1", "T", "null"});
  fs::path j = write("j.yaml", "T: 0.1\nT: 0.2\n");
  error_of(j, {}, {j.string() + ":2", "duplicate"});
  fs::path k = write("k.yaml", "T: [0.1\n");
  error_of(k, {}, {k.string(), "YAML"});
  error_of({}, {"T=nan"}, {"T", "finite"});
  error_of({}, {"T=-0.1"}, {"T", "> 0"});
  error_of({}, {"controller.k_x=.nan"}, {"controller.k_x", "NaN"});
  error_of({}, {"pose_source=gps"}, {"pose_source", "odometry or truth"});
  error_of({}, {"trajectory.name=triangle"}, {"trajectory.name", "triangle"});
  error_of({}, {"robot.urdf=missing.urdf"}, {"robot.urdf", "not found", "missing.urdf"});
  error_of(root_ / "absent.yaml", {}, {"absent.yaml", "cannot open"});
}

TEST_F(ScenarioTest, ResolvedYamlRoundTripsExactly) {
  fs::path csv = write("path.csv", "t,x,y\n0,0,0\n10,1,1\n");
  for (std::vector<std::string> sets :
       {std::vector<std::string>{"T=0.1", "trajectory.speed=0.35", "trajectory.size=3.3",
                                 "initial_offset.theta=0.52359877559829882",
                                 "initial_offset.x=1e-17", "controller.k_x=0.9",
                                 "controller.rule=zn", "controller.note=a: b # c",
                                 "world.floor_friction=0.123456789012345678"},
        std::vector<std::string>{"trajectory.name=csv:" + csv.string(), "pose_source=truth",
                                 "controller.name=pi"},
        std::vector<std::string>{"trajectory.name=lemniscate"}}) {
    Scenario a = load_scenario({}, sets, options_);
    std::string text = to_yaml(a);
    fs::path run = write("run.yaml", text);
    Scenario b = load_scenario(run, {}, options_);
    EXPECT_TRUE(a == b) << text;
    EXPECT_EQ(to_yaml(b), text);
    // operator== is exact (==), so this also checks bit-identical doubles; spot-check one.
    EXPECT_EQ(a.duration, b.duration);
  }
  Scenario c = load_scenario({}, {"controller.note=a: b # c"}, options_);
  Scenario d = load_scenario(write("run2.yaml", to_yaml(c)), {}, options_);
  EXPECT_EQ(d.controller.params.at("note"), "a: b # c");
  EXPECT_FALSE(c == load_scenario({}, {"T=0.10000000000000002"}, options_));
}

TEST(ShippedWorlds, PaperScenariosLoad) {
  const fs::path worlds = fs::path(TRACKLAB_SOURCE_DIR) / "worlds";
  Scenario sq = load_scenario(worlds / "paper-square.yaml");
  EXPECT_EQ(sq.trajectory.name, "square");
  EXPECT_EQ(sq.trajectory.params.at("size"), 4.0);
  EXPECT_EQ(sq.trajectory.params.at("speed"), 0.3);
  EXPECT_EQ(sq.T, 0.1);
  EXPECT_EQ(sq.robot.urdf.filename(), "pioneer3dx.urdf");
  Scenario ci = load_scenario(worlds / "paper-circle.yaml");
  EXPECT_EQ(ci.trajectory.name, "circle");
  EXPECT_EQ(ci.duration, 2 * std::numbers::pi * 4.0 / 0.3);
}


// The reference table in docs/scenarios.md names every key of the scenario's key table, so a key
// added to the table without its documentation fails here.
TEST(ScenarioKeys, EveryKeyIsInTheReference) {
  std::ifstream in(std::string(TRACKLAB_SOURCE_DIR) + "/docs/scenarios.md");
  ASSERT_TRUE(in) << "docs/scenarios.md";
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<std::string> keys = scenario_key_paths();
  EXPECT_GE(keys.size(), 30u);
  for (const std::string& key : keys)
    EXPECT_NE(doc.find("`" + key + "`"), std::string::npos)
        << key << " is not in docs/scenarios.md";
}

// Every key of the table survives to_yaml and load_scenario with a value away from its default,
// and equality sees each one.
TEST(ScenarioKeys, EveryKeyRoundTripsAndCounts) {
  const Scenario base = load_scenario("", {"backend=model"});
  const std::vector<std::string> set = {
      "robot.mass_scale=1.5",  "robot.inertia_scale=0.5",  "robot.wheel_radius_scale=0.98",
      "robot.payload.mass=2",  "robot.payload.x=0.1",      "robot.payload.y=-0.1",
      "robot.payload.z=0.2",   "world.floor_friction=0.4", "T=0.05",
      "duration=12",           "pose_source=truth",        "initial_offset.x=0.3",
      "initial_offset.y=-0.2", "initial_offset.theta=0.1", "model.accel_limits=true",
      "model.report=true",     "model.quantise=true",      "model.odometry_noise=0.01",
      "model.seed=9",          "model.step=0.005",         "limits.max_v=0.4",
      "limits.max_w=1.5",      "limits.max_accel=0.3",     "limits.max_alpha=2"};
  test::TempDir dir;
  for (const std::string& kv : set) {
    std::vector<std::string> o = {"backend=model", kv};
    const Scenario changed = load_scenario("", o);
    EXPECT_FALSE(changed == base) << kv << " is not seen by equality";
    const fs::path file = dir.path() / "run.yaml";
    std::ofstream(file) << to_yaml(changed);
    EXPECT_TRUE(load_scenario(file) == changed) << kv << " does not survive to_yaml";
  }
}

}  // namespace
}  // namespace tracklab
