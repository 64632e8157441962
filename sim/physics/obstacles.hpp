// Static obstacles in the Bullet world: boxes and cylinders (a scenario's `world.obstacles`) and
// the walls and posts of an ARIA 2D-Map file (`world.map`). The robot collides with them; sonar
// rays see them; contacts with them are the bumpers and the log's collisions.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "sim/core/obstacle.hpp"
#include "sim/core/types.hpp"

class btMultiBody;

namespace tracklab {

class World;

// The obstacles' Bullet bodies in a world (static, with the obstacle collision group).
class ObstacleField {
 public:
  ObstacleField(World& world, std::vector<Obstacle> obstacles);  // validates each
  ~ObstacleField();                                              // removes them from the world
  ObstacleField(const ObstacleField&) = delete;
  ObstacleField& operator=(const ObstacleField&) = delete;
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }

 private:
  struct Impl;
  World& world_;
  std::vector<Obstacle> obstacles_;
  std::unique_ptr<Impl> impl_;
};

// Bullet's collision-filter bit of every obstacle: rays that see only obstacles ask for it.
inline constexpr int kObstacleFilter = 64;

// The points where a multibody touches an obstacle now, world frame (m): Bullet's contact
// manifolds after the last step, points within 1 mm.
std::vector<Eigen::Vector3d> obstacle_contacts(World& world, const btMultiBody& body);

}  // namespace tracklab
