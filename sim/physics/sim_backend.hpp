// The Bullet simulation behind the Backend interface: one World, one SimRobot built from a robot
// profile. Also the GroundTruth view, and the visuals' poses for the renderer.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "sim/core/backend.hpp"
#include "sim/physics/obstacles.hpp"
#include "sim/physics/sim_robot.hpp"
#include "sim/physics/world.hpp"
#include "sim/robot/profile.hpp"

namespace tracklab {

struct SimOptions {
  // Gravity and floor friction; the physics step and solver settings are the profile's
  // (physics: section), so set those in the profile (or robot.physics.* overrides).
  WorldParams world;
  SimRobotOptions robot;            // start pose, tyre and caster friction
  std::vector<Obstacle> obstacles;  // static boxes, cylinders, map walls and posts
};

class SimBackend : public Backend, public GroundTruth {
 public:
  explicit SimBackend(const RobotProfile& profile, const SimOptions& options = {});
  explicit SimBackend(const std::filesystem::path& profile_file, const SimOptions& options = {});
  ~SimBackend() override;

  // Backend
  std::string name() const override;  // "sim:<robot name>"
  RobotLimits limits() const override;
  double step_period() const override { return world_->dt(); }
  std::string step_name() const override { return "physics steps"; }
  RobotReport read() override;
  void write(const Twist2& command) override;  // throws on NaN/inf
  void advance(double period) override;        // round(period / dt) steps; throws if period <= 0
  void stop() noexcept override;
  const GroundTruth* ground_truth() const override { return this; }

  // GroundTruth
  Pose2 pose() const override;
  Twist2 twist() const override;
  bool in_contact() const override { return contact_; }
  const std::vector<Obstacle>& obstacles() const;  // as placed in the world

  double time() const { return world_->time(); }  // s, physics steps x dt
  World& world() { return *world_; }
  SimRobot& robot() { return *robot_; }
  const SimRobot& robot() const { return *robot_; }
  std::vector<UrdfMultiBody::PlacedVisual> visuals() const { return robot_->body().visuals(); }

 private:
  std::unique_ptr<World> world_;
  std::unique_ptr<ObstacleField> field_;  // before the robot: removed after it, before the world
  std::unique_ptr<SimRobot> robot_;
  bool contact_ = false;
};

}  // namespace tracklab
