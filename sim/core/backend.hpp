// The one interface between the run loop and a robot, simulated or real, written as ros2_control
// writes SystemInterface: a lifecycle, what each call may throw, and its timing.
//
// Lifecycle (ros2_control's connect -> configure -> activate -> deactivate -> disconnect):
//   constructed: connected and configured (a real robot's handshake and CONFIG read), motors NOT
//     enabled, robot at rest; limits(), step_period(), read() and stop() are valid. A constructor
//     that cannot reach the robot throws. Everything that can refuse a run (the period, the
//     controller's configure, the caps, the output folder) is checked in this state.
//   activate(): enables the motors (a real robot: ENABLE 1, odometry reset, its own speed and
//     acceleration limits written). The last step before the first period; called once.
//   then any number of read / write / advance cycles, each on the thread that owns the backend
//     (backends are not thread-safe; separate instances are independent). write and advance
//     before activate() may throw.
//   stop() (deactivate and disconnect): zero speed first, then motors off and the robot's own
//     settings restored; afterwards only stop() and the const queries are valid. The destructor
//     calls stop().
//
// Errors: read, write and advance throw std::exception (std::runtime_error or a subclass) when the
// robot cannot be driven (a lost link, a NaN command, a bad period). The caller then calls stop()
// and must not cycle again. stop() never throws.
//
// Timing: time is the backend's own (simulated seconds, or the robot's report clock), never the
// wall clock in simulation. advance(period) lets `period` pass in whole step_period()s.
#pragma once

#include <cstddef>
#include <string>

#include "sim/core/types.hpp"

namespace tracklab {

// What only a simulation knows: the true state, beside what the robot reports.
class GroundTruth {
 public:
  virtual ~GroundTruth() = default;
  virtual Pose2 pose() const = 0;    // true pose of the axle centre in the world frame
  virtual Twist2 twist() const = 0;  // true body twist
  // Whether the robot touched an obstacle during the last advance() (the log's contact column).
  virtual bool in_contact() const { return false; }
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;  // "sim:pioneer3dx", "arcos:tcp:host:port"
  virtual RobotLimits limits() const = 0;
  // The backend's own step in s (a physics step, a motor-report cycle): a control period must be
  // a whole number of them, or the robot's time and the reference's drift apart.
  virtual double step_period() const = 0;
  // What the step is called in error messages ("physics steps", "motor-report cycles").
  virtual std::string step_name() const = 0;
  // Enables the motors: the last step before the first period. A simulation has nothing to
  // enable (its robot is driven from construction on); a real robot's backend overrides it.
  virtual void activate() {}
  // Latest motor report; its t is the backend's clock.
  virtual RobotReport read() = 0;
  // Speed command (v, w), clamped to limits(); takes effect after the robot's own latency.
  virtual void write(const Twist2& command) = 0;
  // Lets one control period of the robot's time pass (simulation steps; hardware waits).
  virtual void advance(double period) = 0;
  // Commands zero speed and disables the motors. Idempotent; never throws.
  virtual void stop() noexcept = 0;
  // Why stop() could not reach the robot (its link was gone); empty when it did or needs none.
  virtual std::string stop_error() const { return {}; }
  // How far the loop fell behind a robot that does not wait for it: the reports it never acted
  // on (newer ones had arrived when it came back), and the longest stretch of them skipped in
  // one period, in s of the robot's time. Zero for a simulation, whose time waits for the loop.
  struct Lag {
    std::size_t stale_reports = 0;
    double most_behind = 0;
  };
  virtual Lag lag() const { return {}; }
  // nullptr unless the backend knows the truth (simulation); lives as long as the backend.
  virtual const GroundTruth* ground_truth() const { return nullptr; }
};

}  // namespace tracklab
