// The one interface between the run loop and a robot, simulated or real (cf. ros2_control's
// SystemInterface): read the report, write a speed command, advance one control period.
#pragma once

#include <string>

#include "sim/types.hpp"

namespace tracklab {

// Sim-only knowledge: hardware backends do not implement it.
class GroundTruth {
 public:
  virtual ~GroundTruth() = default;
  virtual Pose2 pose() const = 0;    // true pose of the axle centre in the world frame
  virtual Twist2 twist() const = 0;  // true body twist
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;
  virtual RobotLimits limits() const = 0;
  // Latest motor report; its t is the backend's clock, never the wall clock in simulation.
  virtual RobotReport read() = 0;
  // Speed command (v, w), clamped to limits(); takes effect after the robot's own latency.
  virtual void write(const Twist2& command) = 0;
  // Lets one control period of the robot's time pass (simulation steps; hardware waits).
  virtual void advance(double period) = 0;
  // Commands zero speed and disables the motors. Idempotent; never throws.
  virtual void stop() noexcept = 0;
  // nullptr unless the backend knows the truth (simulation).
  virtual const GroundTruth* ground_truth() const { return nullptr; }
};

}  // namespace tracklab
