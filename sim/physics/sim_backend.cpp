#include "sim/physics/sim_backend.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tracklab {

SimBackend::SimBackend(const RobotProfile& profile, const SimOptions& options)
    : world_(std::make_unique<World>(world_params(profile.physics, options.world))),
      field_(options.obstacles.empty()
                 ? nullptr
                 : std::make_unique<ObstacleField>(*world_, options.obstacles)),
      robot_(std::make_unique<SimRobot>(*world_, profile, options.robot)) {}

const std::vector<Obstacle>& SimBackend::obstacles() const {
  static const std::vector<Obstacle> none;
  return field_ ? field_->obstacles() : none;
}

SimBackend::SimBackend(const std::filesystem::path& profile_file, const SimOptions& options)
    : SimBackend(load_profile(profile_file), options) {}

SimBackend::~SimBackend() = default;

std::string SimBackend::name() const {
  return "sim:" + robot_->body().model().name;
}

RobotLimits SimBackend::limits() const {
  const FirmwareParams& p = robot_->firmware().params();
  return {p.trans_vel_max, p.rot_vel_max};
}

RobotReport SimBackend::read() {
  return robot_->firmware().report(time());
}

void SimBackend::write(const Twist2& command) {
  if (!std::isfinite(command.v) || !std::isfinite(command.w))
    throw std::runtime_error("SimBackend::write: command (" + std::to_string(command.v) + ", " +
                             std::to_string(command.w) + ") is not finite");
  const RobotLimits l = limits();
  robot_->firmware().command(
      time(), {std::clamp(command.v, -l.v_max, l.v_max), std::clamp(command.w, -l.w_max, l.w_max)});
}

void SimBackend::advance(double period) {
  if (!std::isfinite(period) || period <= 0)
    throw std::runtime_error("SimBackend::advance: period must be finite and > 0 s, got " +
                             std::to_string(period));
  contact_ = false;
  for (std::int64_t n = world_->steps_for(period); n > 0; --n) {
    world_->step();
    // Any step of the period in contact counts: a glancing touch between two samples shows too.
    if (field_ && !contact_)
      contact_ = !obstacle_contacts(*world_, robot_->body().multibody()).empty();
  }
}

void SimBackend::stop() noexcept {
  try {
    robot_->firmware().command(time(), {0, 0});
  } catch (...) {  // cannot throw for finite input; stop() must not throw regardless
  }
  robot_->firmware().enable(false);
}

Pose2 SimBackend::pose() const {
  return robot_->true_pose();
}
Twist2 SimBackend::twist() const {
  return robot_->true_twist();
}

}  // namespace tracklab
