// The Pioneer 3-DX's sonar ring as Bullet ray tests: each disc a fan of rays in the horizontal
// plane at its height, the range the nearest obstacle along any of them. Sees obstacles only
// (kObstacleFilter), not the floor or the robots.
#pragma once

#include <vector>

#include "sim/core/types.hpp"

namespace tracklab {

class World;

// One transducer in the robot frame (origin at the axle centre, x forward), SI units.
struct SonarDisc {
  double x = 0, y = 0;  // m
  double heading = 0;   // rad, + counter-clockwise from the robot's x
};

struct SonarParams {
  std::vector<SonarDisc> discs;
  double min_range = 0.0;  // m: readings below it are reported as it
  double max_range = 5.0;  // m: no echo within it reads max_range
  double beam_width = 0;   // rad, full angle of the cone
  int rays = 5;            // rays across the cone, edges included
  double height = 0.2;     // m above the floor
};

// The P3-DX's 16 discs: positions and headings from ARIA's p3dx.p (SonarUnit, mm and degrees,
// about the rotation centre, which is the axle centre); range [0, 5] m and a 15 degree cone as
// MobileSim's Stage model of the Pioneer sonar (pioneer.inc: range [0 5.0], fov 15); the ARCOS
// manual's "some five meters". Height 0.2 m: just under the 0.237 m top plate (estimate).
SonarParams pioneer3dx_sonar();

// One ping of disc i from a robot whose axle centre is at `pose` in the world: the nearest hit
// over the fan, clamped to [min_range, max_range]. No noise (Stage's model has none either).
double sonar_range(World& world, const Pose2& pose, const SonarParams& params, int disc);

}  // namespace tracklab
