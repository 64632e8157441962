#include "render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace tracklab::render {
namespace {

const char* kUsage =
    "valid cameras: top-down, follow[:ROBOT], chase[:ROBOT], fixed:PX,PY,PZ:TX,TY,TZ";

Eigen::Vector3d parse_vec3(const std::string& text, const std::string& whole) {
  Eigen::Vector3d v;
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !in.eof() ||
      !v.allFinite()) {
    throw std::invalid_argument("camera '" + whole + "': '" + text + "' is not X,Y,Z in metres; " +
                                kUsage);
  }
  return v;
}

int parse_robot(const std::string& text, const std::string& whole) {
  try {
    std::size_t used = 0;
    int robot = std::stoi(text, &used);
    if (used == text.size() && robot >= 0) return robot;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("camera '" + whole + "': robot index '" + text +
                              "' is not a non-negative integer");
}

Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  Eigen::Vector3d f = target - eye;
  if (f.norm() < 1e-9) f = -Eigen::Vector3d::UnitZ();
  f.normalize();
  // Straight down (or up) has no horizon: then +y world is up in the image, as on a map.
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (f.cross(up).norm() < 1e-6) up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d s = f.cross(up).normalized();
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m.block<3, 1>(0, 3) = -m.block<3, 3>(0, 0) * eye;
  return m;
}

Eigen::Matrix4d perspective(double fov_y_deg, double aspect, double near, double far) {
  const double f = 1.0 / std::tan(fov_y_deg * M_PI / 360.0);
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = f / aspect;
  p(1, 1) = f;
  p(2, 2) = (far + near) / (near - far);
  p(2, 3) = 2 * far * near / (near - far);
  p(3, 2) = -1;
  return p;
}

Eigen::Matrix4d orthographic(double half_w, double half_h, double near, double far) {
  Eigen::Matrix4d p = Eigen::Matrix4d::Identity();
  p(0, 0) = 1 / half_w;
  p(1, 1) = 1 / half_h;
  p(2, 2) = -2 / (far - near);
  p(2, 3) = -(far + near) / (far - near);
  return p;
}

const Robot& robot_of(const CameraSpec& spec, const Scene& scene) {
  if (spec.robot < 0 || spec.robot >= static_cast<int>(scene.robots.size())) {
    throw std::invalid_argument("camera: robot " + std::to_string(spec.robot) +
                                " does not exist (the scene has " +
                                std::to_string(scene.robots.size()) + ")");
  }
  return scene.robots[spec.robot];
}

View top_down(const Scene& scene, double aspect) {
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::Vector2d lo(inf, inf), hi(-inf, -inf);
  auto add = [&](const Eigen::Vector2d& p, double r) {
    lo = lo.cwiseMin(p - Eigen::Vector2d(r, r));
    hi = hi.cwiseMax(p + Eigen::Vector2d(r, r));
  };
  for (const auto& p : scene.reference.points) add(p, 0);
  for (const auto& robot : scene.robots) {
    add(robot.pose.translation().head<2>(), kRobotRadius);
    for (const auto& p : robot.truth_trail.points) add(p, 0);
    for (const auto& p : robot.odometry_trail.points) add(p, 0);
  }
  if (!(lo.x() <= hi.x())) {
    lo = Eigen::Vector2d(-5, -5);
    hi = Eigen::Vector2d(5, 5);
  }
  const double grow = kTopDownGrow * (hi - lo).maxCoeff() + kTopDownMargin;
  lo.array() -= grow;
  hi.array() += grow;
  const Eigen::Vector2d c = (lo + hi) / 2;
  const double half_w = std::max((hi.x() - lo.x()) / 2, (hi.y() - lo.y()) / 2 * aspect);
  const double half_h = half_w / aspect;
  View v;
  v.view = look_at({c.x(), c.y(), 100}, {c.x(), c.y(), 0});
  v.projection = orthographic(half_w, half_h, 1, 200);
  return v;
}

Eigen::Vector3d heading(const Robot& robot) {
  Eigen::Vector3d x = robot.pose.linear().col(0);
  x.z() = 0;
  return x.norm() < 1e-9 ? Eigen::Vector3d::UnitX() : x.normalized();
}

}  // namespace

const std::vector<std::string>& camera_names() {
  static const std::vector<std::string> names{"top-down", "follow", "chase", "fixed"};
  return names;
}

CameraSpec parse_camera(const std::string& text) {
  CameraSpec spec;
  const auto colon = text.find(':');
  const std::string name = text.substr(0, colon);
  const std::string rest = colon == std::string::npos ? "" : text.substr(colon + 1);
  if (name == "top-down" && colon == std::string::npos) {
    spec.mode = CameraSpec::Mode::top_down;
  } else if (name == "follow" || name == "chase") {
    spec.mode = name == "follow" ? CameraSpec::Mode::follow : CameraSpec::Mode::chase;
    if (colon != std::string::npos) spec.robot = parse_robot(rest, text);
  } else if (name == "fixed") {
    const auto second = rest.find(':');
    if (colon == std::string::npos || second == std::string::npos) {
      throw std::invalid_argument("camera '" + text + "': fixed needs a position and a target; " +
                                  kUsage);
    }
    spec.mode = CameraSpec::Mode::fixed;
    spec.position = parse_vec3(rest.substr(0, second), text);
    spec.target = parse_vec3(rest.substr(second + 1), text);
    if ((spec.position - spec.target).norm() < 1e-6) {
      throw std::invalid_argument("camera '" + text + "': position and target coincide");
    }
  } else {
    throw std::invalid_argument("unknown camera '" + text + "'; " + kUsage);
  }
  return spec;
}

View resolve_view(const CameraSpec& spec, const Scene& scene, int width, int height) {
  const double aspect = static_cast<double>(width) / height;
  View v;
  switch (spec.mode) {
    case CameraSpec::Mode::top_down:
      return top_down(scene, aspect);
    case CameraSpec::Mode::follow: {
      const Eigen::Vector3d p = robot_of(spec, scene).pose.translation();
      // A fixed world offset (south, above): the world does not spin as the robot turns.
      v.view = look_at(p + Eigen::Vector3d(0, -3.5, 4.0), p);
      break;
    }
    case CameraSpec::Mode::chase: {
      const Robot& robot = robot_of(spec, scene);
      const Eigen::Vector3d p = robot.pose.translation();
      const Eigen::Vector3d h = heading(robot);
      v.view = look_at(p - 2.5 * h + Eigen::Vector3d(0, 0, 1.5), p + 1.0 * h);
      break;
    }
    case CameraSpec::Mode::fixed:
      v.view = look_at(spec.position, spec.target);
      break;
  }
  v.projection = perspective(spec.fov_y_deg, aspect, 0.05, 500);
  return v;
}

Eigen::Vector2d project(const View& view, const Eigen::Vector3d& world, int width, int height) {
  const Eigen::Vector4d clip = view.projection * view.view * world.homogeneous();
  const Eigen::Vector2d ndc = clip.head<2>() / clip.w();
  return {(ndc.x() + 1) / 2 * width, (1 - ndc.y()) / 2 * height};
}

}  // namespace tracklab::render
