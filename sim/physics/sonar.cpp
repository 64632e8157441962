#include "sim/physics/sonar.hpp"

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/physics/obstacles.hpp"
#include "sim/physics/world.hpp"

namespace tracklab {

SonarParams pioneer3dx_sonar() {
  // ARIA p3dx.p, SonarUnit <n> <x mm> <y mm> <heading deg>.
  static constexpr double units[16][3] = {
      {69, 136, 90},     {114, 119, 50},     {148, 78, 30},     {166, 27, 10},
      {166, -27, -10},   {148, -78, -30},    {114, -119, -50},  {69, -136, -90},
      {-157, -136, -90}, {-203, -119, -130}, {-237, -78, -150}, {-255, -27, -170},
      {-255, 27, 170},   {-237, 78, 150},    {-203, 119, 130},  {-157, 136, 90}};
  SonarParams p;
  for (const auto& u : units)
    p.discs.push_back({u[0] / 1000, u[1] / 1000, u[2] * std::numbers::pi / 180});
  p.min_range = 0.0;
  p.max_range = 5.0;
  p.beam_width = 15 * std::numbers::pi / 180;
  p.rays = 5;
  p.height = 0.2;
  return p;
}

double sonar_range(World& world, const Pose2& pose, const SonarParams& p, int disc) {
  if (disc < 0 || disc >= static_cast<int>(p.discs.size()))
    throw std::out_of_range("sonar disc " + std::to_string(disc) + " does not exist");
  const SonarDisc& d = p.discs[static_cast<std::size_t>(disc)];
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  const btVector3 from(pose.x + c * d.x - s * d.y, pose.y + s * d.x + c * d.y, p.height);
  double best = p.max_range;
  const int n = std::max(1, p.rays);
  for (int k = 0; k < n; ++k) {
    double off = n == 1 ? 0.0 : p.beam_width * (static_cast<double>(k) / (n - 1) - 0.5);
    double a = pose.theta + d.heading + off;
    btVector3 to = from + btVector3(std::cos(a), std::sin(a), 0) * p.max_range;
    btCollisionWorld::ClosestRayResultCallback cb(from, to);
    cb.m_collisionFilterMask = kObstacleFilter;
    world.bullet().rayTest(from, to, cb);
    if (cb.hasHit()) best = std::min(best, cb.m_closestHitFraction * p.max_range);
  }
  return std::clamp(best, p.min_range, p.max_range);
}

}  // namespace tracklab
