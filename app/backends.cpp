#include "app/backends.hpp"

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

}  // namespace tracklab::app
