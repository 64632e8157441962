#include "sim/physics/world.hpp"

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tracklab {

namespace {

// Bullet's default pools (4096 manifolds and algorithms) are zeroed at construction, which costs
// more than a second of simulation; a few robots need a few dozen, and the pools fall back to the
// heap when full.
btDefaultCollisionConstructionInfo small_pools() {
  btDefaultCollisionConstructionInfo info;
  info.m_defaultMaxPersistentManifoldPoolSize = 256;
  info.m_defaultMaxCollisionAlgorithmPoolSize = 256;
  return info;
}

}  // namespace

struct World::Bullet {
  btDefaultCollisionConfiguration config{small_pools()};
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btStaticPlaneShape floor_shape{btVector3(0, 0, 1), 0};
  btCollisionObject floor;
};

namespace {

// The cost levers (a profile's physics: section) on top of the settings above; the defaults leave Bullet's own.
void apply_solver_choices(const WorldParams& params, btContactSolverInfo& info) {
  info.m_leastSquaresResidualThreshold = params.solver_residual;
  if (params.friction == WorldParams::Friction::box)
    info.m_solverMode |= SOLVER_DISABLE_IMPLICIT_CONE_FRICTION;
  if (params.friction == WorldParams::Friction::single)
    info.m_solverMode &= ~SOLVER_USE_2_FRICTION_DIRECTIONS;
}

void require_finite(double v, const char* what) {
  if (!std::isfinite(v)) throw std::runtime_error(std::string("world: ") + what + " is not finite");
}

}  // namespace

World::World(const WorldParams& params) : params_(params) {
  require_finite(params.dt, "dt");
  if (params.dt <= 0 || params.dt > 0.01)
    throw std::runtime_error("world: dt must be in (0, 0.01] s, got " + std::to_string(params.dt));
  for (int i = 0; i < 3; ++i) require_finite(params.gravity[i], "gravity");
  require_finite(params.floor.friction, "floor.friction");
  require_finite(params.floor.rolling_friction, "floor.rolling_friction");
  require_finite(params.floor.spinning_friction, "floor.spinning_friction");
  if (params.floor.friction < 0 || params.floor.rolling_friction < 0 ||
      params.floor.spinning_friction < 0)
    throw std::runtime_error("world: floor friction coefficients must be >= 0");
  if (params.solver_iterations < 1)
    throw std::runtime_error("world: solver_iterations must be >= 1");
  require_finite(params.solver_residual, "solver_residual");
  if (params.solver_residual < 0) throw std::runtime_error("world: solver_residual must be >= 0");

  bt_ = std::make_unique<Bullet>();
  dynamics_ = &bt_->world;
  dynamics_->setGravity(btVector3(params.gravity.x(), params.gravity.y(), params.gravity.z()));
  btContactSolverInfo& info = dynamics_->getSolverInfo();
  info.m_numIterations = params.solver_iterations;
  // Without the second direction Bullet constrains only one tangent per contact: a rolling wheel
  // (zero slip velocity) would get an arbitrary one and could slide sideways.
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  info.m_solverMode &= ~SOLVER_RANDMIZE_ORDER;  // determinism
  apply_solver_choices(params, info);

  btCollisionObject& floor = bt_->floor;
  floor.setCollisionShape(&bt_->floor_shape);
  floor.setFriction(params.floor.friction);
  floor.setRollingFriction(params.floor.rolling_friction);
  floor.setSpinningFriction(params.floor.spinning_friction);
  floor.setRestitution(0);
  floor.setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
  dynamics_->addCollisionObject(&floor, btBroadphaseProxy::StaticFilter,
                                btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
}

World::~World() {
  if (bt_) dynamics_->removeCollisionObject(&bt_->floor);
}

std::int64_t World::steps_for(double seconds) const {
  const double n = std::isfinite(seconds) ? std::round(seconds / params_.dt) : 0;
  if (!(n >= 1 && n <= 1e9))
    throw std::runtime_error("world: " + std::to_string(seconds) +
                             " s is not between one physics step (" + std::to_string(params_.dt) +
                             " s) and 1e9 of them");
  return static_cast<std::int64_t>(n);
}

void World::step() {
  for (auto& [id, hook] : pre_) hook(steps_);
  // maxSubSteps = 0: exactly one step of dt, no accumulator in floating time.
  dynamics_->stepSimulation(params_.dt, 0);
  ++steps_;
  for (auto& [id, hook] : post_) hook(steps_);
}

int World::add_pre_step(Hook hook) {
  pre_.emplace_back(next_hook_id_, std::move(hook));
  return next_hook_id_++;
}

int World::add_post_step(Hook hook) {
  post_.emplace_back(next_hook_id_, std::move(hook));
  return next_hook_id_++;
}

void World::remove_hook(int id) {
  for (auto* v : {&pre_, &post_})
    v->erase(std::remove_if(v->begin(), v->end(), [id](const auto& h) { return h.first == id; }),
             v->end());
}

}  // namespace tracklab
