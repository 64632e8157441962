// A recorded command stream replayed on the simulated robot, and the sim-to-real gap: how far
// the simulation's answer under the log's own commands is from what the robot reported.
#pragma once

#include <vector>

#include "sim/calibrate/log.hpp"
#include "sim/core/types.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab::calibrate {

// Which simulated robot: the firmware and motors without a body (fast: the drive train of
// `serve --physics firmware`), or the Bullet robot `tracklab run` drives.
enum class Plant { firmware, bullet };
const char* plant_name(Plant plant);

// The simulated robot of `profile` under the log's commands, each sent when its row's report
// was read, one period apart: the report it gives at each row (row k's report is read before
// row k's command is sent, as the recorder does). Throws std::runtime_error when the log's
// period is not a whole number of the plant's steps or the profile cannot be simulated.
std::vector<RobotReport> replay(const RobotProfile& profile, const CommandLog& log, Plant plant);

// Throws std::runtime_error naming the log's excite.yaml (or CSV) unless it is of the profile's
// robot: its period the profile's report period, over ARCOS the CONFIG's encoder resolution
// (ticks_mm) and SIP cycle the profile's, under sim/model the profile's robot name.
void check_log_matches(const CommandLog& log, const RobotProfile& profile);

// The sim-to-real gap of one log: RMS over its rows of simulated minus recorded odometry
// position (m), heading (rad, wrapped), and body v (m/s) and w (rad/s).
struct Gap {
  double position = 0, heading = 0, v = 0, w = 0;
};
Gap sim_to_real_gap(const CommandLog& log, const std::vector<RobotReport>& simulated);

}  // namespace tracklab::calibrate
