// `tracklab robot check`'s closed-loop lap: the robot of a profile tracking a small square under a
// built-in controller, its ground truth against its odometry. A straight drive and a turn on the
// spot (physics/robot_setup.hpp) can each look clean while a lap still strays: slip builds up at
// the corners, where the wheels accelerate and the caster swings round.
#pragma once

#include <filesystem>
#include <string>

namespace tracklab::session {

struct LapReport {
  std::string controller;    // the built-in that drove it
  double side = 0;           // m, the square's side
  double duration = 0;       // s, one lap at the reference's speed
  double peak_drift = 0;     // m, largest distance between odometry and ground truth
  double final_drift = 0;    // m, the same at the end of the lap
  double peak_tracking = 0;  // m, largest ground-truth distance from the reference
};

// One lap of a `side` m square at `speed` m/s on a floor of the given friction, under
// `controller`. Throws as a run does on a bad profile.
LapReport drive_lap(const std::filesystem::path& profile, double floor_friction, double side = 1.0,
                    double speed = 0.2, const std::string& controller = "lacr-kinematic");

}  // namespace tracklab::session
