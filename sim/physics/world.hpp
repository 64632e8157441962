// The physics world: a Bullet Featherstone multibody world with gravity, a flat floor and a fixed
// step. Several robots may share one world; each registers a pre-step hook for its actuators.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Core>

class btMultiBodyDynamicsWorld;

namespace tracklab {

// The floor's contact material. Bullet multiplies it by each link's own coefficient.
struct FloorParams {
  double friction = 0.9;           // Coulomb coefficient (rubber on sealed concrete ~0.8-1.0)
  double rolling_friction = 0.0;   // m, lever arm of the rolling-resistance torque per newton
  double spinning_friction = 0.0;  // m, same for torsion about the contact normal
};

struct WorldParams {
  double dt = 1e-3;                      // s, fixed physics step (1 kHz)
  Eigen::Vector3d gravity{0, 0, -9.81};  // m/s^2
  FloorParams floor;
  // Sequential-impulse sweeps per step. At 5 the tyres' friction rows no longer converge: odometry
  // drift over 10 m grows from 1 mm to 22 mm (sim_physics_drive_test); 10 costs ~10 % more.
  int solver_iterations = 10;
  // The solver's other settings (a robot profile's physics: section sets them).
  // Sweeps stop early once the squared residual falls below this (0: always every sweep).
  double solver_residual = 0;
  // Tyre friction rows: two directions solved as one cone, two apart (a box), or one direction.
  enum class Friction { cone, box, single };
  Friction friction = Friction::cone;
};

class World {
 public:
  explicit World(const WorldParams& params = {});  // throws on a bad dt or non-finite value
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Advances one fixed step: the pre-step hooks in registration order, Bullet, the post-step hooks.
  void step();
  std::int64_t steps() const { return steps_; }  // physics steps taken so far
  double time() const { return static_cast<double>(steps_) * params_.dt; }  // s, steps x dt
  double dt() const { return params_.dt; }
  // The whole number of steps nearest `seconds`: how every caller turns a period into steps, so
  // a recorder splitting a period into frames and the backend stepping it agree to the step.
  // Throws unless seconds is finite and between one step and 1e9 of them.
  std::int64_t steps_for(double seconds) const;
  const WorldParams& params() const { return params_; }

  // Hooks get the step index: before a step, of the step about to run (0, 1, ...); after it, the
  // number of steps taken (1, 2, ...), so time() is then the end of the step.
  using Hook = std::function<void(std::int64_t step)>;
  int add_pre_step(Hook hook);   // actuators: torques for the coming step; returns an id
  int add_post_step(Hook hook);  // sensors and controllers that sample the new state
  void remove_hook(int id);

  btMultiBodyDynamicsWorld& bullet() { return *dynamics_; }

 private:
  struct Bullet;  // the Bullet objects the world owns, in construction order
  WorldParams params_;
  std::unique_ptr<Bullet> bt_;
  btMultiBodyDynamicsWorld* dynamics_ = nullptr;
  std::int64_t steps_ = 0;
  std::vector<std::pair<int, Hook>> pre_, post_;
  int next_hook_id_ = 0;
};

}  // namespace tracklab
