// A scenario's world with obstacles: the keys as YAML and --set, their errors, the
// replay, and a run into a wall: the log's contact column and metrics.json's collision count.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/session/backends.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab {
namespace {

std::string write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

TEST(Obstacles, ScenarioKeysListAndMap) {
  test::TempDir dir;
  write(dir.path() / "room.map", "2D-Map\nLINES\n2000 -1000 2000 1000\nDATA\n0 1500\n");
  const auto file = write(dir.path() / "w.yaml",
                          "world:\n  map: room.map\n  map_wall_height: 0.3\n  obstacles:\n"
                          "    - {shape: box, x: 1, y: 2, length: 0.5, width: 0.2, height: 0.4}\n"
                          "    - {shape: cylinder, x: -1, y: 0, radius: 0.1, height: 1}\n");
  Scenario s = load_scenario(file, {"world.obstacles.1.x=-2"});
  ASSERT_EQ(s.world.obstacles.size(), 2u);
  EXPECT_EQ(s.world.obstacles[0].shape, Obstacle::Shape::Box);
  EXPECT_DOUBLE_EQ(s.world.obstacles[0].width, 0.2);
  EXPECT_EQ(s.world.obstacles[1].shape, Obstacle::Shape::Cylinder);
  EXPECT_DOUBLE_EQ(s.world.obstacles[1].x, -2);  // the --set
  EXPECT_EQ(s.world.map, dir.path() / "room.map");
  auto all = world_obstacles(s);
  ASSERT_EQ(all.size(), 4u);  // two given, one wall, one post
  EXPECT_DOUBLE_EQ(all[2].height, 0.3);
  // run.yaml replays the same world.
  const auto replay = write(dir.path() / "run.yaml", to_yaml(s));
  EXPECT_TRUE(load_scenario(replay) == s);
}

TEST(Obstacles, BadObstaclesNameTheKey) {
  auto error = [](const std::vector<std::string>& set) {
    try {
      load_scenario({}, set);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error({"world.obstacles.0.shape=cone"}).find("expected box or cylinder"),
            std::string::npos);
  EXPECT_NE(error({"world.obstacles.0.shape=box", "world.obstacles.0.length=1",
                   "world.obstacles.0.height=1"})
                .find("width must be"),
            std::string::npos);
  EXPECT_NE(error({"world.obstacles.1.shape=box"}).find("without gaps"), std::string::npos);
  EXPECT_NE(error({"world.obstacles.0.shape=box", "world.obstacles.0.radius=1"})
                .find("a box has no radius"),
            std::string::npos);
  EXPECT_NE(error({"world.obstacles.0.colour=red"}).find("unknown obstacle field"),
            std::string::npos);
  EXPECT_NE(error({"world.map=/nonexistent.map"}).find("world.map"), std::string::npos);
  // 00 is not another name of 0: one obstacle, one key per field.
  const std::string zero = error({"world.obstacles.0.shape=box", "world.obstacles.00.x=1"});
  EXPECT_NE(zero.find("no leading zeros"), std::string::npos) << zero;
  EXPECT_NE(zero.find("world.obstacles.00.x"), std::string::npos) << zero;
}

TEST(Obstacles, ARunIntoAWallLogsTheContactAndCountsOneCollision) {
  // The 4 m line at 0.3 m/s from the origin heading +x; a wall's face at x = 1.5 m. The bumper
  // (front face 0.21 m ahead of the axle) meets it when the axle is at 1.29 m, at about
  // t = 1.29 / 0.3 + 0.5 s of ramp: after that the robot pushes against it, in contact, to the end.
  const Scenario s = load_scenario({}, {"trajectory.name=line", "trajectory.size=4",
                                        "controller.name=lacr-kinematic", "duration=10"});
  Controller controller = Controller::load(s.controller.name);
  auto reference = make_trajectory(s.trajectory.name, s.trajectory.params);
  SimOptions options;
  Obstacle wall;
  wall.x = 1.51;
  wall.length = 0.02;
  wall.width = 3;
  wall.height = 0.5;
  options.obstacles = {wall};
  SimBackend sim(load_profile(s.robot.profile), options);
  controller.configure({}, s.T, sim.limits());
  RunConfig config;
  config.T = s.T;
  config.duration = s.duration;
  TrackingRun run(sim, controller, *reference, config);
  double first_contact = -1, max_x = 0;
  while (!run.done()) {
    auto row = run.step();
    ASSERT_TRUE(row) << run.error();
    EXPECT_TRUE(row->contact == 0 || row->contact == 1);
    if (row->contact == 1 && first_contact < 0) first_contact = row->t;
    max_x = std::max(max_x, row->x_true);
    run.advance();
  }
  EXPECT_GT(first_contact, 1.29 / 0.3);  // not before the bumper can reach the wall
  EXPECT_LT(first_contact, 1.29 / 0.3 + 2.5);
  EXPECT_LT(max_x, 1.5 - 0.21 + 0.01);  // the wall holds: 1 cm of Bullet's contact slop
  const Metrics m = run.metrics();
  // Exactly one: the reference runs on to 4 m, so the controller keeps pushing the bumper
  // against the fixed wall from the first touch to the end; the contact never lifts (a 9 kg robot
  // pressed at the PID's duty does not bounce off a static box), so there is one onset.
  EXPECT_EQ(m.collisions, 1u);
  EXPECT_NE(metrics_to_json(m).find("\"collisions\": "), std::string::npos);
}

TEST(Obstacles, TheModelBackendRefusesThem) {
  const Scenario s = load_scenario(
      {}, {"world.obstacles.0.shape=cylinder", "world.obstacles.0.x=1", "world.obstacles.0.y=1",
           "world.obstacles.0.radius=0.1", "world.obstacles.0.height=0.5", "backend=model"});
  try {
    session::make_backend(s, {}, {});
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("obstacles need --backend sim"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("--set world.obstacles.0.shape=cylinder"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace tracklab
