#include "sim/physics/robot_setup.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "sim/core/format.hpp"
#include "sim/physics/sim_backend.hpp"

namespace tracklab {

namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

DriveGeometry find_drive_wheels(const UrdfModel& m) {
  std::vector<Eigen::Isometry3d> rest(m.links.size(), Eigen::Isometry3d::Identity());
  // Whether a link hangs below a joint that moves (a caster's swivel, a steering joint): a wheel
  // there turns with it, so it cannot be a fixed-axle drive wheel whatever its axis at rest.
  std::vector<bool> on_moving_joint(m.links.size(), false);
  for (size_t l = 1; l < m.links.size(); ++l) {
    const UrdfJoint& j = m.joints[m.links[l].parent_joint];
    rest[l] = rest[j.parent] * j.origin;
    on_moving_joint[l] = on_moving_joint[j.parent] || j.type != UrdfJoint::Type::Fixed;
  }
  DriveGeometry g;
  for (const UrdfJoint& j : m.joints) {
    if (j.type != UrdfJoint::Type::Continuous) continue;
    if (on_moving_joint[j.parent]) continue;  // a caster wheel on its swivel
    const Eigen::Isometry3d& w = rest[j.child];
    const Eigen::Vector3d axis = w.linear() * j.axis;
    if (std::abs(axis.y()) < 0.99) continue;  // a swivel or a steering joint, not a drive wheel
    for (const UrdfCollision& c : m.links[j.child].collisions) {
      const Eigen::Isometry3d f = w * c.origin;
      const bool cylinder = c.geometry.type == Geometry::Type::Cylinder &&
                            std::abs(f.linear().col(2).dot(axis)) > 1 - 1e-6;
      if (!cylinder && c.geometry.type != Geometry::Type::Sphere) continue;
      DriveWheel d{j.name,
                   m.links[j.child].name,
                   c.geometry.size.x(),
                   f.translation().x(),
                   f.translation().y(),
                   f.translation().z()};
      (d.y > 0 ? g.left : g.right).push_back(d);
      break;
    }
  }
  // Drive wheels come in pairs symmetric about the body's centre line (one pair, or several for
  // skid steer): a lateral wheel with no mirror image on the other side (a caster on a fixed
  // axle, an idler) is left out, unless that would leave a side with none.
  const auto mirrored = [](const DriveWheel& a, const std::vector<DriveWheel>& others) {
    for (const DriveWheel& b : others) {
      const double tol = 0.05 * std::abs(a.y - b.y);  // 5 % of the track
      if (std::abs(a.x - b.x) <= tol && std::abs(a.y + b.y) <= tol &&
          std::abs(a.radius - b.radius) <= 0.05 * a.radius)
        return true;
    }
    return false;
  };
  std::vector<DriveWheel> left, right;
  for (const DriveWheel& d : g.left)
    if (mirrored(d, g.right)) left.push_back(d);
  for (const DriveWheel& d : g.right)
    if (mirrored(d, g.left)) right.push_back(d);
  if (!left.empty() && !right.empty()) g.left = std::move(left), g.right = std::move(right);
  auto by_x = [](const DriveWheel& a, const DriveWheel& b) { return a.x > b.x; };
  std::sort(g.left.begin(), g.left.end(), by_x);
  std::sort(g.right.begin(), g.right.end(), by_x);
  if (g.left.empty() || g.right.empty())
    throw std::runtime_error(
        m.file.string() + ": no drive wheel on the " + (g.left.empty() ? "left" : "right") +
        " side: expected a continuous joint with a lateral axis (body y at rest) whose child "
        "link has a cylinder collision about that axis (or a sphere)");
  double yl = 0, yr = 0;
  for (const auto& w : g.left) g.radius_left += w.radius / g.left.size(), yl += w.y / g.left.size();
  for (const auto& w : g.right)
    g.radius_right += w.radius / g.right.size(), yr += w.y / g.right.size();
  g.separation = yl - yr;
  return g;
}

std::string profile_skeleton(const UrdfModel& m, const DriveGeometry& g,
                             const std::string& urdf_ref, double top_speed) {
  if (!std::isfinite(top_speed) || !(top_speed > 0))
    throw std::invalid_argument("top speed: expected a number > 0 m/s");
  const double r = 0.5 * (g.radius_left + g.radius_right);
  const double mass = m.total_mass();
  const int wheels = static_cast<int>(g.left.size() + g.right.size());
  // A generic 12 V motor: kt 0.01 N m/A, geared so the no-load rim speed is 1.3 x the top
  // speed (headroom for the wheel loop), the current limited to push 0.3 g.
  const double V = 12, kt = 0.01, R = 1.0, eff = 0.7;
  const double gear = std::clamp(V * r / (kt * 1.3 * top_speed), 1.0, 1000.0);
  const double current =
      std::clamp(0.3 * mass * 9.81 * r / (wheels * kt * gear * eff), 0.01, 100.0);
  const double rim_per_duty = V * r / (kt * gear);
  // The rotor seen at the wheel (x gear^2) as a tenth of the robot's own mass per wheel: a
  // generic rotor of 1e-6 kg m^2 behind a 100:1 gear would weigh like ten robots.
  const double rotor = 0.1 * mass * r * r / (wheels * gear * gear);
  const double kp = 5.3 / rim_per_duty;  // the Pioneer's loop gain: 4 duty per m/s x 1.33 m/s
  const double w_top = 2 * top_speed / g.separation;
  auto list = [](const std::vector<DriveWheel>& ws) {
    std::string s = "[";
    for (size_t i = 0; i < ws.size(); ++i) s += (i ? ", " : "") + ws[i].joint;
    return s + "]";
  };
  std::string o;
  o +=
      "# Robot profile for " + m.name + ", written by `tracklab robot init` from " + urdf_ref +
      ".\n# SI units. Each value is MEASURED (read from the URDF), DEFAULT (a documented generic\n"
      "# value, derived from --top-speed " +
      num(top_speed) + " m/s and the URDF's mass " + num(mass) +
      " kg) or FILL IN\n# (take it from the robot's data sheet). Then: `tracklab robot "
      "check THIS.yaml`, `tracklab identify\n# --profile THIS.yaml` and copy its models below.\n\n";
  o += "urdf: " + urdf_ref + "   # MEASURED: the file this profile was made from\n";
  if (g.left.size() == 1 && g.right.size() == 1) {
    o += "left_wheel_joint: " + g.left[0].joint +
         "    # MEASURED: continuous, lateral axis, y > 0\n";
    o += "right_wheel_joint: " + g.right[0].joint +
         "  # MEASURED: continuous, lateral axis, y < 0\n";
  } else {
    o += "left_wheel_joints: " + list(g.left) + "    # MEASURED: driven together (skid steer)\n";
    o += "right_wheel_joints: " + list(g.right) + "  # MEASURED\n";
  }
  o += "# contact:                 # optional, by link: wins over the URDF's <gazebo> "
       "mu1/mu2/kp/kd\n"
       "#   caster_link: {friction: 0.1, rolling_friction: 0.0, restitution: 0.0}\n"
       "# package_path: [..]       # optional: folders holding the package:// meshes' packages\n\n";
  o += "motor:                      # FILL IN from the motor's data sheet; DEFAULT a generic 12 V "
       "motor\n";
  o += "  battery_voltage: 12.0     # V, DEFAULT\n";
  o += "  resistance: " + num(R) + "           # ohm, DEFAULT\n";
  o += "  torque_constant: " + num(kt) + "     # N m/A, DEFAULT\n";
  o += "  gear_ratio: " + num(gear) + "        # DEFAULT: no-load rim speed = 1.3 x top speed\n";
  o += "  gear_efficiency: " + num(eff) + "     # DEFAULT\n";
  o += "  current_limit: " + num(current) + "    # A, DEFAULT: pushes 0.3 g with every wheel\n";
  o += "  rotor_inertia: " + num(rotor) +
       "   # kg m^2 at the shaft, DEFAULT: x gear^2 = 0.1 x mass x r^2 per wheel\n";
  o += "  viscous_friction: 0.001   # N m s/rad at the wheel, DEFAULT\n\n";
  o += "firmware:\n";
  o += "  wheel_radius_left: " + num(g.radius_left) + "    # m, MEASURED (the firmware's belief)\n";
  o += "  wheel_radius_right: " + num(g.radius_right) + "   # m, MEASURED\n";
  o +=
      "  wheel_separation: " + num(g.separation) + "     # m, MEASURED (track between the sides)\n";
  o += "  encoder_ticks_per_rev: 4096  # FILL IN: counts per wheel turn\n";
  o += "  servo_rate: 100.0         # Hz, DEFAULT wheel-loop rate\n";
  o += "  kp: " + num(kp) + "         # duty per m/s, DEFAULT: loop gain 5.3 (as the Pioneer's)\n";
  o += "  ki: " + num(10 * kp) + "        # duty per m, DEFAULT: PI zero at 10 rad/s\n";
  o += "  kd: 0.0\n  max_duty: 1.0\n";
  o += "  trans_accel: 0.5          # m/s^2, DEFAULT\n  trans_decel: 0.5          # m/s^2, "
       "DEFAULT\n";
  o += "  rot_accel: " + num(0.5 * 2 / g.separation) +
       "        # rad/s^2, DEFAULT: 0.5 m/s^2 at the rims\n";
  o += "  rot_decel: " + num(0.5 * 2 / g.separation) + "        # rad/s^2, DEFAULT\n";
  o += "  trans_vel_max: " + num(0.9 * top_speed) + "     # m/s, DEFAULT 0.9 x top\n";
  o += "  rot_vel_max: " + num(0.9 * w_top) + "       # rad/s, DEFAULT\n";
  o += "  trans_vel_top: " + num(top_speed) + "     # m/s, FILL IN (DEFAULT --top-speed)\n";
  o += "  rot_vel_top: " + num(w_top) + "       # rad/s, DEFAULT: top speed at each rim\n";
  o += "  trans_latency: 0.02       # s, DEFAULT: host link\n  rot_latency: 0.02         # s, "
       "DEFAULT\n";
  o += "  report_period: 0.1        # s, DEFAULT: odometry period (the scenarios' T)\n";
  o += "  watchdog_timeout: 2.0     # s, DEFAULT\n";
  o += "  stall_duty: 0.95\n  stall_time: 0.5\n  stall_speed: " + num(0.05 * top_speed) + "\n\n";
  o += "models:                     # FILL IN from `tracklab identify --profile THIS.yaml`\n";
  o += "  linear: {k: 1.0, tau: " + num(0.52 * top_speed / 0.5) +
       ", t0: 0.1}   # DEFAULT: a ramp at trans_accel read as 0.52 T\n";
  o += "  angular: {k: 1.0, tau: 0.2, t0: 0.1}  # DEFAULT\n";
  return o;
}

StanceReport check_stance(const RobotProfile& profile, double floor_friction, double settle_time,
                          double drive_time) {
  SimOptions options;
  options.world.floor.friction = floor_friction;
  SimBackend sim(profile, options);
  SimRobot& robot = sim.robot();
  const UrdfMultiBody& body = robot.body();
  StanceReport r;
  r.urdf_mass = body.model().total_mass();
  r.bullet_mass = body.mass();
  r.no_load_rim_speed = profile.motor.battery_voltage /
                        (profile.motor.torque_constant * profile.motor.gear_ratio) * 0.5 *
                        (robot.wheel_radius_left() + robot.wheel_radius_right());
  sim.write({0, 0});
  sim.advance(settle_time);
  const Eigen::Matrix3d R = body.base_pose().linear();
  r.roll = std::atan2(R(2, 1), R(2, 2));
  r.pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const std::vector<int> touching = body.links_in_contact();
  for (int l : touching) r.touching.push_back(body.model().links[l].name);
  for (int side = 0; side < 2; ++side)
    for (int j : robot.wheel_joints(side)) {
      const int link = body.model().joints[j].child;
      if (std::find(touching.begin(), touching.end(), link) == touching.end())
        r.wheels_off.push_back(body.model().links[link].name);
    }
  r.tipped = std::abs(r.roll) > 0.35 || std::abs(r.pitch) > 0.35 || !r.wheels_off.empty();
  if (r.tipped || drive_time <= 0) return r;

  const RobotReport start = sim.read();
  const Pose2 truth0 = sim.pose();
  const double v = 0.5 * profile.firmware.trans_vel_max;
  const double T = profile.firmware.report_period;
  for (double t = 0; t < drive_time - 1e-9; t += T) {
    sim.write({v, 0});
    sim.advance(T);
  }
  const RobotReport end = sim.read();
  const Pose2 truth1 = sim.pose();
  for (double t = 0; t < 1.0 - 1e-9; t += T) {  // stop before turning
    sim.write({0, 0});
    sim.advance(T);
  }
  const RobotReport turn0 = sim.read();
  const Pose2 truth2 = sim.pose();
  // At most 2.5 rad (less than half a turn), so wrapped headings still compare.
  const double w = 0.5 * profile.firmware.rot_vel_max;
  r.turn_time = std::min(0.5 * drive_time, 2.5 / w);
  for (double t = 0; t < r.turn_time - 1e-9; t += T) {
    sim.write({0, w});
    sim.advance(T);
  }
  for (double t = 0; t < 1.0 - 1e-9; t += T) {
    sim.write({0, 0});
    sim.advance(T);
  }
  const RobotReport turn1 = sim.read();
  const Pose2 truth3 = sim.pose();
  sim.stop();
  r.odom_turn = std::remainder(turn1.odom.theta - turn0.odom.theta, 2 * std::numbers::pi);
  r.true_turn = std::remainder(truth3.theta - truth2.theta, 2 * std::numbers::pi);
  auto along = [](const Pose2& a, const Pose2& b, double& fwd, double& lat, double& head) {
    const double dx = b.x - a.x, dy = b.y - a.y;
    fwd = std::cos(a.theta) * dx + std::sin(a.theta) * dy;
    lat = -std::sin(a.theta) * dx + std::cos(a.theta) * dy;
    head = std::remainder(b.theta - a.theta, 2 * std::numbers::pi);
  };
  r.drive_time = drive_time;
  along(start.odom, end.odom, r.odom_forward, r.odom_lateral, r.odom_heading);
  along(truth0, truth1, r.true_forward, r.true_lateral, r.true_heading);
  return r;
}

}  // namespace tracklab
