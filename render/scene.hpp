// A neutral description of one frame: what to draw, in world coordinates (m, rad), with no
// knowledge of the simulator. The app fills it from the simulation each frame.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace tracklab::render {

// Linear RGBA, each channel 0..1.
using Rgba = Eigen::Vector4f;

// One visual primitive placed in the world.
struct Shape {
  enum class Kind { box, cylinder, sphere, mesh };
  Kind kind = Kind::box;
  // box: full extents (x, y, z); cylinder: (radius, unused, length) along its local z, centred;
  // sphere: (radius, unused, unused); mesh: scale per axis.
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  std::string mesh;  // mesh file (STL, COLLADA, OBJ...) when kind == mesh
  Rgba color{0.7f, 0.7f, 0.7f, 1.0f};
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // world pose of the shape's frame
};

// A polyline drawn on the floor (z = 0), constant width in pixels.
struct Polyline {
  std::vector<Eigen::Vector2d> points;  // m, world x-y
  Rgba color{1, 0, 0, 1};
  double width_px = 3;  // at 720 px image height; scaled with the image height
};

// What the HUD shows about one robot; unset values are left out.
struct RobotStatus {
  std::optional<double> v_cmd, w_cmd;    // m/s, rad/s: commanded
  std::optional<double> v, w;            // m/s, rad/s: measured
  std::optional<double> position_error;  // m, distance to the current reference point
};

// One robot: its visual shapes, its base pose (for cameras and framing) and its trails.
struct Robot {
  std::string name;  // legend and HUD label (the controller's name in a comparison)
  Rgba color{0.1f, 0.3f, 0.9f, 1.0f};                      // legend colour
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // base frame, x forward, z up
  std::vector<Shape> shapes;
  Polyline truth_trail;     // ground-truth path so far
  Polyline odometry_trail;  // what odometry believed, in another colour
  RobotStatus status;
};

struct Scene {
  double time = 0;  // s, simulated; shown in the HUD
  std::vector<Robot> robots;
  std::vector<Shape> world;  // static obstacles, walls...
  Polyline reference{{}, {0.85f, 0.05f, 0.05f, 1.0f}, 3};
  bool show_hud = true;
  std::vector<std::string> hud_extra;  // more HUD lines, after the generated ones
  bool show_legend = true;             // name + colour per robot, when there are robots
};

// The HUD lines the renderer draws for a scene (time, then one line per robot, then extras).
std::vector<std::string> hud_lines(const Scene& scene);

}  // namespace tracklab::render
