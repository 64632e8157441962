// The recorder behind `tracklab excite`: drives a backend through a plan, one command per control
// period, and keeps every report with the command sent after it.
#pragma once

#include <functional>
#include <stop_token>

#include "sim/calibrate/log.hpp"
#include "sim/calibrate/plan.hpp"
#include "sim/core/backend.hpp"

namespace tracklab::calibrate {

// Every command passes through this before the backend, given the latest report: the one place
// speed caps and a geofence apply. The default passes the plan's command as it is.
using CommandGate = std::function<Twist2(const Twist2& planned, const RobotReport& latest)>;

struct RecordOptions {
  CommandGate gate;      // empty: the plan's commands as they are
  std::stop_token stop;  // requested (Ctrl-C): stop the robot, record nothing
  std::function<void(std::size_t row, std::size_t rows)> progress;  // after each period
};

// What the backend is, for excite.yaml: its name, and over ARCOS the robot's SYNC2 identity and
// CONFIG (in SI); under sim/model `robot` names the profile's robot.
RobotIdentity identify_backend(const Backend& backend, const std::string& robot);

// Enables the motors (Backend::activate: the caller has run every check), drives `backend` through
// the plan at plan.period (a whole number of the backend's steps) and returns the log; the backend
// is stopped on every path (after the last period, on a throw, on options.stop) before this
// returns or throws. Throws std::runtime_error when stopped early.
CommandLog record(Backend& backend, const ExcitePlan& plan, const RobotIdentity& robot,
                  const RecordOptions& options = {});

}  // namespace tracklab::calibrate
