// The simulator behind the ARCOS server: a world of robots as sim/hardware/arcos/server.hpp wants
// it, either full Bullet physics or the firmware and motors alone.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sim/core/obstacle.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/hardware/arcos/served_robot.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab::session {

// The served world's contents (Bullet only): floor, obstacles, where the first robot starts.
struct ServedWorldOptions {
  // Coulomb coefficient: a scenario's default world.floor_friction, so that `serve` without
  // --world stands the robot on the floor `tracklab run` does (FloorParams' 0.9 made the two
  // differ from the first friction row that reached its bound).
  double floor_friction = Scenario::World{}.floor_friction;
  std::vector<Obstacle> obstacles;
  Pose2 start;  // robot i starts 3 m further along y than robot i-1
  // `serve --out DIR`: DIR/robot-<i>/log.csv, a run's columns once per report period, from the
  // robot's first client on (x_ref, y_ref repeat the odometry: a served robot has no reference;
  // v_ref, w_ref and v_cmd, w_cmd are the set-point the firmware was given). Bullet only.
  std::filesystem::path out;
  // `serve --video FILE`: the world from the first client's connection on, in simulated time.
  std::filesystem::path video;
  std::string camera = "top-down";  // top-down frames the whole world
  int width = 1280, height = 720, fps = 30;
};

// Completes serve --out's logs (renamed into place); returns the files written. Throws naming
// the file on a write error.
std::vector<std::string> finish_served_world(arcos::ServedWorld& world);

// `robots` copies of the profile's robot in one world; physics is "bullet" (the full simulation,
// robots 3 m apart along y, with sonar and bumpers against the obstacles) or "firmware" (the
// drive train without Bullet, no obstacles). Throws std::invalid_argument naming --robots or
// --physics.
std::unique_ptr<arcos::ServedWorld> make_served_world(const RobotProfile& profile, int robots,
                                                      const std::string& physics,
                                                      const ServedWorldOptions& options = {});

}  // namespace tracklab::session
