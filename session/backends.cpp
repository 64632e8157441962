#include "session/backends.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hardware/arcos/arcos_backend.hpp"
#include "physics/sim_backend.hpp"

namespace tracklab::session {

std::unique_ptr<Backend> make_backend(const Scenario& s, const Pose2& start_pose,
                                      const BackendOptions& options) {
  if (s.backend == "sim") {
    if (!options.serial.empty() || !options.connect.empty() || options.dry_run)
      throw std::runtime_error("--serial, --connect and --dry-run are for --backend arcos");
    RobotProfile profile = load_profile(s.robot.profile);
    profile.urdf = s.robot.urdf;  // the scenario may swap the body and keep the drive train
    return make_sim_backend(profile, s.world.floor_friction, start_pose);
  }
  if (s.backend == "arcos") {
    arcos::ArcosOptions arcos;
    if (!options.connect.empty()) arcos.connect = options.connect;
    arcos.serial = options.serial;
    arcos.dry_run = options.dry_run;
    return std::make_unique<arcos::ArcosBackend>(arcos);
  }
  throw std::runtime_error("backend: unknown backend '" + s.backend + "' (expected sim or arcos)");
}

void check_period(Backend& backend, double T) {
  const double step = backend.step_period();
  const double n = T / step;
  if (std::llround(n) < 1 || std::abs(n - std::llround(n)) > 1e-6) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "T: %g s is not a whole number of the robot's %s (%g s)", T,
                  backend.step_name().c_str(), step);
    throw std::runtime_error(buf);
  }
}

std::unique_ptr<Backend> make_sim_backend(const RobotProfile& profile, double floor_friction,
                                          const Pose2& start) {
  SimOptions sim;
  sim.world.floor.friction = floor_friction;
  sim.robot.start = start;
  return std::make_unique<SimBackend>(profile, sim);
}

}  // namespace tracklab::session
