// Backends by name: `sim` (the Bullet Pioneer) and `arcos` (a real robot, or anything speaking
// ARCOS, over serial or TCP). The one place the app picks an implementation of Backend.
#pragma once

#include <memory>

#include "app/run_session.hpp"

namespace tracklab::app {

std::unique_ptr<Backend> make_backend(const Scenario& scenario, const Pose2& start_pose,
                                      const BackendOptions& options);

}  // namespace tracklab::app
