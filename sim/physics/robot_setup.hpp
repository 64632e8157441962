// Bringing a robot in from its URDF: finding its drive wheels, a commented profile skeleton, and
// the checks `tracklab robot check` reports (stance on the floor, contacts, a straight drive).
#pragma once

#include <string>
#include <vector>

#include "sim/physics/urdf_model.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab {

// One drive wheel found in a URDF, in the root link's frame with every joint at zero.
struct DriveWheel {
  std::string joint, link;
  double radius = 0;           // m, its rolling cylinder's (or sphere's)
  double x = 0, y = 0, z = 0;  // m, wheel centre
};

// The drive wheels of a URDF by side, and the geometry the firmware needs.
struct DriveGeometry {
  std::vector<DriveWheel> left, right;       // each side's wheels, front to back
  double radius_left = 0, radius_right = 0;  // m, mean of the side's wheels
  double separation = 0;  // m, between the sides' mean wheel centres (track width)
};

// Continuous joints whose axis is lateral (body y) at rest and whose child link rolls on a
// cylinder about that axis (or a sphere); a robot's casters are on other joints (a swivel, or
// fixed). Throws std::runtime_error "FILE: ..." if a side has none.
DriveGeometry find_drive_wheels(const UrdfModel& model);

// A profile for the URDF (`urdf_ref` as the profile should name it), every key commented as
// measured from the URDF, a documented default derived from `top_speed` (m/s) and the mass, or a
// value to fill in from the robot's data sheet. It loads as it is.
std::string profile_skeleton(const UrdfModel& model, const DriveGeometry& geometry,
                             const std::string& urdf_ref, double top_speed);

// What the robot does when set on the floor and left alone, then driven straight.
struct StanceReport {
  double urdf_mass = 0;                 // kg, the URDF's links summed
  double bullet_mass = 0;               // kg, as the multibody holds it
  double roll = 0, pitch = 0;           // rad, after settling
  std::vector<std::string> touching;    // links with a floor contact after settling
  std::vector<std::string> wheels_off;  // drive wheel links without one
  bool tipped = false;  // rolled or pitched beyond 0.35 rad (20 degrees), or wheels off
  // A straight drive at half trans_vel_max for `drive_time`: where odometry and ground truth
  // put the robot (distance along its start heading, sideways, heading change).
  double drive_time = 0;
  double odom_forward = 0, odom_lateral = 0, odom_heading = 0;
  double true_forward = 0, true_lateral = 0, true_heading = 0;
  // Then a turn on the spot at half rot_vel_max for `turn_time` (drive_time / 2, at most 2.5 rad):
  // the heading change each saw (a dragging caster makes the wheels slip, unseen by odometry).
  double turn_time = 0, odom_turn = 0, true_turn = 0;
  double no_load_rim_speed = 0;  // m/s, battery / (kt x gear) x wheel radius
};

// Loads the robot, lets it settle for `settle_time` s with the motors holding still, then
// drives. Throws as SimBackend does on a bad profile or URDF.
StanceReport check_stance(const RobotProfile& profile, double floor_friction,
                          double settle_time = 1.0, double drive_time = 4.0);

}  // namespace tracklab
