// The recorder behind `tracklab excite`: drives a backend through a plan, one command per control
// period, and keeps every report with the command sent after it.
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>
#include <stop_token>
#include <string>

#include "sim/calibrate/log.hpp"
#include "sim/calibrate/plan.hpp"
#include "sim/core/backend.hpp"
#include "sim/experiment/safety.hpp"

namespace tracklab::calibrate {

// Every command passes through this before the backend, given the latest report: the one place
// speed caps and a geofence apply. The default passes the plan's command as it is.
using CommandGate = std::function<Twist2(const Twist2& planned, const RobotReport& latest)>;

struct RecordOptions {
  CommandGate gate;      // empty: the plan's commands as they are
  std::stop_token stop;  // requested (Ctrl-C): stop the robot, record nothing
  std::function<void(std::size_t row, std::size_t rows)> progress;  // after each period
};

// The run loop's safety for an excitation, as its command gate: the caps and the soft start
// (CommandLimiter) on every command, and the fence on every report. Leaving the fence sends zero
// at once, then zero each period until the robot reports rest (the firmware brakes it on its own
// deceleration profile, motors on), and then throws FenceExit, so record() stops the robot.
class SafetyGate {
 public:
  // `limits`: effective_limits() of caps check_limits() accepted; `period`: the plan's, s;
  // `brake_timeout`: s of zero commands after which the robot is stopped even if still moving.
  SafetyGate(const CommandLimits& limits, std::optional<Fence> fence, double period,
             double brake_timeout = 5);
  Twist2 operator()(const Twist2& planned, const RobotReport& latest);
  // As RecordOptions::gate; this object must outlive the recording.
  CommandGate gate() {
    return [this](const Twist2& p, const RobotReport& r) { return (*this)(p, r); };
  }
  // The robot left the fence (braking, or braked and stopped).
  bool fenced() const { return braking_since_ >= 0; }
  // "left the fence X0,Y0,X1,Y1 at t = ... (margin ...)": empty unless fenced().
  const std::string& why() const { return why_; }
  double clamped_time() const { return saturation_.total(); }  // s at a cap

 private:
  CommandLimiter limiter_;
  std::optional<Fence> fence_;
  double period_, brake_timeout_;
  std::size_t n_ = 0;
  double braking_since_ = -1;
  std::string why_;
  SaturationWatch saturation_;
};

// Thrown through record() by SafetyGate once the robot that left the fence is at rest.
struct FenceExit : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What the backend is, for excite.yaml: its name, and over ARCOS the robot's SYNC2 identity and
// CONFIG (in SI); under sim/model `robot` names the profile's robot.
RobotIdentity identify_backend(const Backend& backend, const std::string& robot);

// Drives `backend` through the plan at plan.period (a whole number of the backend's steps) and
// returns the log. The backend comes connected with its motors off and every check done: the
// first thing this does is activate() it (enable the motors). It returns the log; the backend is
// stopped on every path (after the last period, on a throw, on options.stop) before this returns or
// throws. Throws std::runtime_error when stopped early.
CommandLog record(Backend& backend, const ExcitePlan& plan, const RobotIdentity& robot,
                  const RecordOptions& options = {});

}  // namespace tracklab::calibrate
