// The records that cross the backend interface. SI units: m, rad, s.
#pragma once

namespace tracklab {

// Planar pose in the odometry (or world) frame.
struct Pose2 {
  double x = 0, y = 0, theta = 0;  // m, m, rad
};

// Body twist of a unicycle.
struct Twist2 {
  double v = 0;  // m/s, forward
  double w = 0;  // rad/s, counter-clockwise
};

// What the robot reports each motor-report cycle: only what a real Pioneer would tell.
struct RobotReport {
  double t = 0;                    // s, backend time at which the report was produced
  Pose2 odom;                      // encoder odometry, as quantised by the firmware
  Twist2 twist;                    // body speeds measured from the encoders
  double v_left = 0, v_right = 0;  // m/s, wheel rim speeds
  double battery = 0;              // V
  bool stall_left = false, stall_right = false;
  bool motors_enabled = false;
};

// The robot's command limits; commands are clamped to these before they are sent.
struct RobotLimits {
  double v_max = 0;  // m/s
  double w_max = 0;  // rad/s
};

}  // namespace tracklab
