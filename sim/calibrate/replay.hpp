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

// What the Bullet robot's body is against its URDF, beyond the profile: the drive geometry it
// really has (the firmware keeps believing the profile's), a payload, the tyres' and casters'
// friction. The parts of a robot its own reports cannot see, or see only through dynamics.
struct Body {
  double wheel_radius_scale_left = 1, wheel_radius_scale_right = 1;  // tyre radius / the URDF's
  double track_scale = 1;                  // the drive wheels' lateral offsets / the URDF's
  double payload_mass = 0, payload_x = 0;  // kg fixed to the axle centre's link, m forward of it
  double tyre_friction = 1;                // the tyres' Coulomb coefficient, times the floor's
  double caster_friction = -1;  // N m, Coulomb friction of every caster joint; < 0: the URDF's
  bool operator==(const Body&) const = default;
};

// What the Bullet robot of `profile` has with `body`: its drive geometry (m) and the largest
// Coulomb friction of its caster joints (N m).
struct DriveGeometry {
  double wheel_radius_left = 0, wheel_radius_right = 0, wheel_separation = 0;
  double caster_friction = 0;
};
DriveGeometry drive_geometry(const RobotProfile& profile, const Body& body = {});

// The simulated robot of `profile` under the log's commands, each sent when its row's report
// was read, one period apart: the report it gives at each row (row k's report is read before
// row k's command is sent, as the recorder does). Throws std::runtime_error when the log's
// period is not a whole number of the plant's steps or the profile cannot be simulated. `body`
// acts on the Bullet robot only (the firmware plant has none). `truth`, when given, receives the
// Bullet robot's true pose, in the frame of its pose at the first row: at each of log.truth's
// times (to the physics step) when the log has measured poses, else at each row (the firmware
// plant: nothing).
std::vector<RobotReport> replay(const RobotProfile& profile, const CommandLog& log, Plant plant,
                                const Body& body = {}, std::vector<Pose2>* truth = nullptr);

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
