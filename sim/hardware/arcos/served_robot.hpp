// What the ARCOS server needs from a simulated robot and its world, in SI. hardware/ knows only
// this; app/cmd_serve.cpp adapts the simulator (SimBackend + Firmware) to it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "sim/core/types.hpp"

namespace tracklab::arcos {

// The firmware's fixed numbers the CONFIG packet and the server's conversions need.
struct RobotCaps {
  double trans_vel_top = 0, rot_vel_top = 0;  // m/s, rad/s: absolute maxima
  double trans_vel_max = 0, rot_vel_max = 0;  // m/s, rad/s: defaults of SETV / SETRV
  double trans_accel = 0, trans_decel = 0;    // m/s^2, defaults of SETA
  double rot_accel = 0, rot_decel = 0;        // rad/s^2, defaults of SETRA
  double wheel_separation = 0;                // m, to turn VEL2's wheel speeds into (v, w)
  double ticks_per_m = 0;                     // encoder ticks per metre of rim travel
  double watchdog_timeout = 2.0;              // s
  double report_period = 0.1;                 // s, SIP cycle
  int sonars = 0;                             // sonar discs, numbered 0.., 8 to an array
  double sonar_max_range = 5.0;               // m, reported when no echo returns
  bool bumpers = false;                       // 5 front and 5 rear bumper segments (P3-DX)
};

// Bumper segments pressed (ARIA's order): front bit i counted from the robot's left, rear bit i
// the segment opposite front i (at its angle + 180 deg), so rear bit 0 is the rear right.
struct Bumps {
  std::uint8_t front = 0, rear = 0;
};

// One robot as the firmware would see the host's commands. Calls happen at the robot's time.
class ServedRobot {
 public:
  virtual ~ServedRobot() = default;
  virtual RobotCaps caps() const = 0;
  virtual void command(const Twist2& cmd) = 0;  // VEL + RVEL set-point; feeds the watchdog
  virtual void keepalive() = 0;                 // feeds the watchdog only
  virtual void enable(bool on) = 0;
  virtual void set_max_speeds(double v_max, double w_max) = 0;
  virtual void set_accelerations(double trans_accel, double trans_decel, double rot_accel,
                                 double rot_decel) = 0;
  virtual void reset_odometry() = 0;
  // ESTOP: halt now, overriding the deceleration (the session ignores motion until ENABLE 1).
  virtual void estop() = 0;
  virtual RobotReport report() const = 0;  // latest motor report (odometry, speeds, battery)
  virtual std::int64_t encoder_left() const { return 0; }  // absolute ticks, for ENCODER packets
  virtual std::int64_t encoder_right() const { return 0; }
  // One ping of sonar disc i now: the range to the nearest echo in m, or caps().sonar_max_range.
  virtual double sonar_range(int /*disc*/) { return caps().sonar_max_range; }
  virtual Bumps bumps() const { return {}; }  // bumper segments in contact now
  // Ground truth where the robot is simulated (axle centre; body-frame v, w), for the log.
  virtual std::optional<Pose2> true_pose() const { return std::nullopt; }
  virtual std::optional<Twist2> true_twist() const { return std::nullopt; }
  virtual void connected() {}  // a client has connected (`serve --out` logs from the first)
};

// The world the robots live in: one step advances all of them.
class ServedWorld {
 public:
  virtual ~ServedWorld() = default;
  virtual std::size_t robot_count() const = 0;
  virtual ServedRobot& robot(std::size_t i) = 0;
  virtual double time() const = 0;         // s, simulated
  virtual double step_period() const = 0;  // s, simulated time per advance()
  virtual void advance() = 0;
};

}  // namespace tracklab::arcos
