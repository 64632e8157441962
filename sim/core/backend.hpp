// The one interface between the run loop and a robot, simulated or real, written as ros2_control
// writes SystemInterface: a lifecycle, what each call may throw, and its timing.
//
// Lifecycle: constructed = connected and configured, motors enabled, robot at rest (a constructor
// that cannot reach the robot throws). Then any number of read / write / advance cycles, each on
// the thread that owns the backend (backends are not thread-safe; separate instances are
// independent). stop() ends it: zero speed, motors off; afterwards only stop() and the const
// queries are valid. The destructor calls stop().
//
// Errors: read, write and advance throw std::exception (std::runtime_error or a subclass) when the
// robot cannot be driven (a lost link, a NaN command, a bad period). The caller then calls stop()
// and must not cycle again. stop() never throws.
//
// Timing: time is the backend's own (simulated seconds, or the robot's report clock), never the
// wall clock in simulation. advance(period) lets `period` pass in whole step_period()s.
#pragma once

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
  // nullptr unless the backend knows the truth (simulation); lives as long as the backend.
  virtual const GroundTruth* ground_truth() const { return nullptr; }
};

}  // namespace tracklab
