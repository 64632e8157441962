#include "sim/session/backends.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "sim/hardware/arcos/arcos_backend.hpp"
#include "sim/physics/sim_backend.hpp"
#include "sim/robot/model_backend.hpp"

namespace tracklab::session {

namespace {

void refuse_link_options(const BackendOptions& options) {
  if (!options.serial.empty() || !options.connect.empty() || options.dry_run)
    throw std::runtime_error("--serial, --connect and --dry-run are for --backend arcos");
}

std::unique_ptr<Backend> make_sim(const Scenario& s, const Pose2& start_pose,
                                  const BackendOptions& options) {
  refuse_link_options(options);
  SimOptions sim;
  sim.world.floor.friction = s.world.floor_friction;
  sim.robot.start = start_pose;
  sim.robot.body.mass_scale = s.robot.mass_scale;
  sim.robot.body.inertia_scale = s.robot.inertia_scale;
  sim.robot.body.payload_mass = s.robot.payload.mass;
  sim.robot.body.payload_position = {s.robot.payload.x, s.robot.payload.y, s.robot.payload.z};
  sim.robot.wheel_radius_scale = s.robot.wheel_radius_scale;
  sim.obstacles = world_obstacles(s);
  return std::make_unique<SimBackend>(load_robot_profile(s), sim);
}

std::unique_ptr<Backend> make_model(const Scenario& s, const Pose2& start_pose,
                                    const BackendOptions& options) {
  refuse_link_options(options);
  // The paper's plant: the robot's FOPDT models (the profile's, or --models FILE's) as the
  // robot itself. Body keys (masses, payload, wheel radius) have no meaning for it.
  for (const std::string& k : robot_variation_keys(s))
    if (!k.starts_with("robot.models.") && !k.starts_with("robot.firmware."))
      throw std::runtime_error(s.origin(k) + ": " + k +
                               ": the model backend has no body to vary (it takes "
                               "robot.models.* and robot.firmware.*); use --backend sim");
  RobotProfile profile = load_robot_profile(s);
  std::tie(profile.linear, profile.angular) = load_models(s, options.models);
  try {
    return std::make_unique<ModelBackend>(profile, s.model, start_pose);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());
  }
}

std::unique_ptr<Backend> make_arcos(const Scenario& s, const Pose2&,
                                    const BackendOptions& options) {
  // A real robot is what it is: a scenario that changes it cannot be run on one.
  if (const std::vector<std::string> keys = robot_variation_keys(s); !keys.empty()) {
    std::string list;
    for (const std::string& k : keys) list += (list.empty() ? "" : ", ") + k;
    throw std::runtime_error(s.origin(keys.front()) + ": " + list +
                             ": the arcos backend drives a real robot, which cannot be varied; "
                             "remove the robot variation keys or use --backend sim");
  }
  arcos::ArcosOptions arcos;
  if (!options.connect.empty()) arcos.connect = options.connect;
  arcos.serial = options.serial;
  arcos.lockstep = options.lockstep;
  arcos.dry_run = options.dry_run;
  // The caps for the firmware too, so it holds the robot to them if the host stalls.
  auto set = [](double cap) { return std::isfinite(cap) ? cap : 0.0; };
  arcos.firmware = {set(s.limits.v_max), set(s.limits.w_max), set(s.limits.accel),
                    set(s.limits.alpha)};
  return std::make_unique<arcos::ArcosBackend>(arcos);
}

}  // namespace

const std::vector<BackendKind>& backend_kinds() {
  static const std::vector<BackendKind> kinds = {
      {"sim", "the Bullet robot: wheel-level dynamics and the firmware model", true, true, true,
       false, make_sim},
      {"model", "the paper's plant: the robot's FOPDT models, optionally its firmware effects",
       true, true, false, false, make_model},
      {"arcos", "a real robot, or anything speaking ARCOS, over serial or TCP", false, false, false,
       true, make_arcos},
  };
  return kinds;
}

const BackendKind& backend_kind(const std::string& name) {
  std::string names;
  for (const BackendKind& k : backend_kinds()) {
    if (name == k.name) return k;
    names += std::string(names.empty() ? "" : ", ") + k.name;
  }
  throw std::runtime_error("backend: unknown backend '" + name + "' (expected one of " + names +
                           ")");
}

std::unique_ptr<Backend> make_backend(const Scenario& s, const Pose2& start_pose,
                                      const BackendOptions& options) {
  const BackendKind& kind = backend_kind(s.backend);
  // Obstacles exist only in the Bullet world: the model has no body to stop, and a real robot's
  // (or a served one's) walls are where that robot is.
  if (!kind.world && (!s.world.obstacles.empty() || !s.world.map.empty())) {
    const std::string key = s.world.map.empty() ? "world.obstacles.0.shape" : "world.map";
    throw std::runtime_error(s.origin(key) + ": " + key.substr(0, key.find(".0")) +
                             ": obstacles need --backend sim (the " + s.backend +
                             " backend has no Bullet world; give them to `tracklab serve "
                             "--world` for a served robot)");
  }
  return kind.make(s, start_pose, options);
}

void GuardedBackend::activate() {
  const std::lock_guard lock(mutex_);
  inner_->activate();
}

RobotReport GuardedBackend::read() {
  const std::lock_guard lock(mutex_);
  return inner_->read();
}

void GuardedBackend::write(const Twist2& command) {
  const std::lock_guard lock(mutex_);
  inner_->write(command);
}

void GuardedBackend::advance(double period) {
  const std::lock_guard lock(mutex_);
  inner_->advance(period);
}

void GuardedBackend::stop() noexcept {
  const std::lock_guard lock(mutex_);
  inner_->stop();
}

std::string GuardedBackend::stop_error() const {
  const std::lock_guard lock(mutex_);
  return inner_->stop_error();
}

Backend::Lag GuardedBackend::lag() const {
  const std::lock_guard lock(mutex_);
  return inner_->lag();
}

bool GuardedBackend::stop_within(std::chrono::milliseconds wait) noexcept {
  const std::unique_lock lock(mutex_, wait);
  if (!lock.owns_lock()) return false;
  inner_->stop();
  return true;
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
