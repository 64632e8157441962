#include "sim/session/robot_check.hpp"

#include <algorithm>
#include <cmath>

#include "sim/core/format.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::session {

LapReport drive_lap(const std::filesystem::path& profile, double floor_friction, double side,
                    double speed, const std::string& controller) {
  LapReport r;
  r.controller = controller;
  r.side = side;
  r.duration = 4 * side / speed;
  const Scenario s =
      load_scenario({}, {"robot.profile=" + profile.string(), "trajectory.name=square",
                         set_number("trajectory.size", side), set_number("trajectory.speed", speed),
                         set_number("duration", r.duration), "controller.name=" + controller,
                         set_number("world.floor_friction", floor_friction), "backend=sim"});
  PreparedRun run = prepare_run(s, std::nullopt);
  TrackingRun loop(*run.backend, *run.controller, *run.reference, run.config);
  while (!loop.done()) {
    if (const auto row = loop.step()) {
      const double drift = std::hypot(row->x - row->x_true, row->y - row->y_true);
      r.peak_drift = std::max(r.peak_drift, drift);
      r.final_drift = drift;
      r.peak_tracking =
          std::max(r.peak_tracking, std::hypot(row->x_true - row->x_ref, row->y_true - row->y_ref));
    }
    if (!loop.done()) loop.advance();
  }
  if (loop.status() == RunStatus::failed) throw std::runtime_error(loop.error());
  return r;
}

}  // namespace tracklab::session
