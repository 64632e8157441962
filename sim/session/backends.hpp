// Backends by name: `sim` (the Bullet Pioneer), `model` (the paper's FOPDT plant) and `arcos` (a
// real robot, or anything speaking ARCOS, over serial or TCP). The one place the app picks an
// implementation of Backend.
#pragma once

#include <memory>

#include "sim/robot/profile.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::session {

std::unique_ptr<Backend> make_backend(const Scenario& scenario, const Pose2& start_pose,
                                      const BackendOptions& options);

// The Bullet Pioneer of `profile` on a floor of the given friction, at `start`.
std::unique_ptr<Backend> make_sim_backend(const RobotProfile& profile, double floor_friction,
                                          const Pose2& start = {});

// Throws unless T is a whole number of the backend's own steps (physics steps in simulation,
// motor-report cycles over ARCOS): otherwise the robot's time and the reference's drift apart.
void check_period(Backend& backend, double T);

}  // namespace tracklab::session
