#include "app/backends.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hardware/arcos/arcos_backend.hpp"
#include "sim/sim_backend.hpp"

namespace tracklab::app {

std::unique_ptr<Backend> make_backend(const Scenario& s, const Pose2& start_pose,
                                      const BackendOptions& options) {
  if (s.backend == "sim") {
    if (!options.serial.empty() || !options.connect.empty() || options.dry_run)
      throw std::runtime_error("--serial, --connect and --dry-run are for --backend arcos");
    SimOptions sim;
    sim.world.floor.friction = s.world.floor_friction;
    sim.robot.start = start_pose;
    RobotProfile profile = load_profile(s.robot.profile);
    profile.urdf = s.robot.urdf;  // the scenario may swap the body and keep the drive train
    return std::make_unique<SimBackend>(profile, sim);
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
  double step = 0;
  const char* what = "";
  if (auto* sim = dynamic_cast<SimBackend*>(&backend)) {
    step = sim->world().dt(), what = "physics steps";
  } else if (auto* arcos = dynamic_cast<arcos::ArcosBackend*>(&backend)) {
    step = arcos->config().sip_cycle > 0 ? arcos->config().sip_cycle * 1e-3 : 0.1;  // ms
    what = "motor-report cycles";
  } else {
    return;
  }
  const double n = T / step;
  if (std::llround(n) < 1 || std::abs(n - std::llround(n)) > 1e-6) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "T: %g s is not a whole number of the robot's %s (%g s)", T,
                  what, step);
    throw std::runtime_error(buf);
  }
}

}  // namespace tracklab::app
