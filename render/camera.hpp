// Camera choices and the view they give of a scene.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "render/scene.hpp"

namespace tracklab::render {

// Which camera, and its parameters. Distances in m, angles in degrees (field of view only).
struct CameraSpec {
  enum class Mode { top_down, follow, chase, fixed };
  Mode mode = Mode::top_down;
  int robot = 0;                       // follow / chase: which robot of the scene
  Eigen::Vector3d position{0, -6, 6};  // fixed: eye, world
  Eigen::Vector3d target{0, 0, 0};     // fixed: point looked at, world
  double fov_y_deg = 50;               // perspective cameras (all but top-down)
};

// The valid camera names, for error messages and help.
const std::vector<std::string>& camera_names();

// "top-down" | "follow[:ROBOT]" | "chase[:ROBOT]" | "fixed:PX,PY,PZ:TX,TY,TZ".
// Throws std::invalid_argument naming the valid cameras on anything else.
CameraSpec parse_camera(const std::string& text);

// A camera resolved for one frame: OpenGL-convention view and projection matrices.
struct View {
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();        // world -> eye (looking down -z)
  Eigen::Matrix4d projection = Eigen::Matrix4d::Identity();  // eye -> clip
};

// Top-down framing: the box of reference, trails and robots, grown by this fraction plus margin.
inline constexpr double kTopDownGrow = 0.05;   // of the larger side, each side
inline constexpr double kTopDownMargin = 0.5;  // m, each side
inline constexpr double kRobotRadius = 0.35;   // m, assumed footprint when framing robots

// Resolves spec for a width x height image of scene. Throws std::invalid_argument when the
// spec refers to a robot the scene does not have.
View resolve_view(const CameraSpec& spec, const Scene& scene, int width, int height);

// Pixel position (x right, y down, origin at the top-left corner) of a world point.
Eigen::Vector2d project(const View& view, const Eigen::Vector3d& world, int width, int height);

}  // namespace tracklab::render
