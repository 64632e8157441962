#include "sim/physics/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sim/physics/world.hpp"

namespace tracklab {

namespace {

[[noreturn]] void fail(const RobotProfile& p, const std::string& what) {
  throw std::runtime_error(p.file.string() + ": " + what);
}

// Every link frame in the root link's frame with all joints at zero.
std::vector<Eigen::Isometry3d> rest_frames(const UrdfModel& m) {
  std::vector<Eigen::Isometry3d> t(m.links.size(), Eigen::Isometry3d::Identity());
  for (size_t l = 1; l < m.links.size(); ++l) {
    const UrdfJoint& j = m.joints[m.links[l].parent_joint];
    t[l] = t[j.parent] * j.origin;
  }
  return t;
}

// The lowest point of a collision shape placed at `f` in the root frame (a box's lowest corners
// averaged, a cylinder's lowest rim point, a hull's lowest vertex).
Eigen::Vector3d lowest_point(const UrdfCollision& c, const Eigen::Isometry3d& f) {
  const Eigen::Vector3d& s = c.geometry.size;
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  switch (c.geometry.type) {
    case Geometry::Type::Sphere:
      return f.translation() - s.x() * z;
    case Geometry::Type::Cylinder: {
      const Eigen::Vector3d a = f.linear().col(2);
      Eigen::Vector3d p = f.translation() - 0.5 * s.z() * std::abs(a.z()) * (a.z() > 0 ? a : -a);
      const Eigen::Vector3d down = -(z - z.dot(a) * a);
      if (down.norm() > 1e-9) p += s.x() * down.normalized();
      return p;
    }
    case Geometry::Type::Box:
    case Geometry::Type::Mesh: {
      std::vector<Eigen::Vector3d> pts;
      if (c.geometry.type == Geometry::Type::Mesh) {
        for (const auto& q : c.points) pts.push_back(f * q);
      } else {
        for (int k = 0; k < 8; ++k)
          pts.push_back(f * Eigen::Vector3d((k & 1 ? 0.5 : -0.5) * s.x(),
                                            (k & 2 ? 0.5 : -0.5) * s.y(),
                                            (k & 4 ? 0.5 : -0.5) * s.z()));
      }
      double lo = HUGE_VAL;
      for (const auto& q : pts) lo = std::min(lo, q.z());
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int n = 0;
      for (const auto& q : pts)
        if (q.z() < lo + 1e-6) sum += q, ++n;
      return sum / n;
    }
  }
  return f.translation();
}

// Can the drive wheels all touch a flat floor with the rest of the robot standing on it? The
// wheels' bottoms must be level, and the robot may pitch about the axle (small angles) until
// every other collision is at or above the floor; a caster ahead that is too low and one behind
// that is too low cannot both be cleared. Returns the root link's height when the lowest point
// touches the floor (the robot then settles onto its wheels).
double check_stance(const UrdfModel& model, const std::vector<Eigen::Isometry3d>& rest,
                    const RobotProfile& profile, const std::vector<std::string>& names,
                    const std::vector<int>& wheel_links, const std::vector<double>& bottom,
                    double base_height) {
  constexpr double kTol = 2e-3;  // m; URDF dimensions are often rounded to the millimetre
  const double floor_z = *std::min_element(bottom.begin(), bottom.end());
  for (size_t w = 0; w < bottom.size(); ++w)
    if (bottom[w] > floor_z + kTol)
      fail(profile, "wheel joint '" + names[w] + "': its wheel does not touch the floor: its " +
                        "bottom is " + std::to_string(1e3 * (bottom[w] - floor_z)) +
                        " mm above the lowest drive wheel's (expected level drive wheels)");
  double x_axle = 0;
  for (int l : wheel_links) x_axle += rest[l].translation().x();
  x_axle /= static_cast<double>(wheel_links.size());
  // Links below a drive wheel's joint roll with it; everything else must clear the floor.
  std::vector<bool> wheel(model.links.size(), false);
  for (size_t l = 0; l < model.links.size(); ++l) {
    for (int w : wheel_links) wheel[l] = wheel[l] || static_cast<int>(l) == w;
    if (!wheel[l] && model.links[l].parent_joint >= 0)
      wheel[l] = wheel[model.joints[model.links[l].parent_joint].parent];
  }
  double lo = -HUGE_VAL, hi = HUGE_VAL;  // feasible pitch (rad, nose up +)
  std::string lo_link, hi_link;
  double lowest = floor_z;
  for (size_t l = 0; l < model.links.size(); ++l) {
    if (wheel[l]) continue;
    for (const UrdfCollision& c : model.links[l].collisions) {
      const Eigen::Vector3d p = lowest_point(c, rest[l] * c.origin);
      lowest = std::min(lowest, p.z());
      const double h = p.z() - floor_z, x = p.x() - x_axle;  // nose up by t lifts it by x t
      if (std::abs(x) < 1e-2) {
        if (h < -kTol)
          fail(profile, "link '" + model.links[l].name + "' reaches " + std::to_string(-1e3 * h) +
                            " mm below the drive wheels' bottom " +
                            "beside the axle: the wheels cannot touch the floor");
        continue;
      }
      const double bound = -(h + kTol) / x;  // h + kTol + x t >= 0
      if (x > 0 && bound > lo) lo = bound, lo_link = model.links[l].name;
      if (x < 0 && bound < hi) hi = bound, hi_link = model.links[l].name;
    }
  }
  if (lo > hi)
    fail(profile, "the drive wheels cannot touch the floor: link '" + lo_link + "' (ahead) and " +
                      "link '" + hi_link + "' (behind) reach below the wheels' bottom and " +
                      "hold them up; expected the wheels and casters to stand level (check " +
                      "the caster joints' z in " + profile.urdf.string() + ")");
  return std::max(base_height, -lowest);
}

// Links that roll: a cylinder collision about its movable (non-prismatic) parent joint's axis and
// centred on it, in the link's own frame. The drive wheels and the caster wheel of a Pioneer.
std::vector<int> rolling_links(const UrdfModel& m) {
  std::vector<int> out;
  for (size_t l = 1; l < m.links.size(); ++l) {
    const UrdfJoint& j = m.joints[m.links[l].parent_joint];
    if (j.type == UrdfJoint::Type::Fixed || j.type == UrdfJoint::Type::Prismatic) continue;
    for (const UrdfCollision& c : m.links[l].collisions) {
      const Eigen::Vector3d axis = c.origin.linear().col(2);
      const Eigen::Vector3d centre = c.origin.translation();
      if (c.geometry.type == Geometry::Type::Cylinder && std::abs(axis.dot(j.axis)) > 1 - 1e-9 &&
          (centre - centre.dot(j.axis) * j.axis).norm() < 1e-6) {
        out.push_back(static_cast<int>(l));
        break;
      }
    }
  }
  return out;
}

// physics.wheel_contact: sphere: every rolling cylinder becomes a sphere of its radius. On a flat
// floor it touches at the same point (the tyres are round in section already), with a cheaper
// collision test.
void spheres_for_wheels(UrdfModel& m) {
  for (int l : rolling_links(m))
    for (UrdfCollision& c : m.links[l].collisions)
      if (c.geometry.type == Geometry::Type::Cylinder)
        c.geometry = {Geometry::Type::Sphere, Eigen::Vector3d::Constant(c.geometry.size.x()), ""};
}

// What joint `j` moves, at rest: the moment of inertia about its axis (kg m^2), or for a prismatic
// joint the mass (kg).
double inertia_about(const UrdfModel& m, const std::vector<Eigen::Isometry3d>& rest, int j) {
  const UrdfJoint& joint = m.joints[j];
  const Eigen::Vector3d a = rest[joint.child].linear() * joint.axis;
  const Eigen::Vector3d p = rest[joint.child].translation();
  double sum = 0;
  for (size_t l = 1; l < m.links.size(); ++l) {
    int k = static_cast<int>(l);
    while (k > 0 && k != joint.child) k = m.joints[m.links[k].parent_joint].parent;
    if (k != joint.child) continue;
    const UrdfLink& link = m.links[l];
    if (joint.type == UrdfJoint::Type::Prismatic) {
      sum += link.mass;
      continue;
    }
    const Eigen::Isometry3d f = rest[l] * link.inertial_origin;
    const Eigen::Vector3d r = f.translation() - p;
    const Eigen::Vector3d perp = r - r.dot(a) * a;
    sum += a.dot(f.linear() * link.inertia * f.linear().transpose() * a) +
           link.mass * perp.squaredNorm();
  }
  return sum;
}

}  // namespace

WorldParams world_params(const PhysicsParams& physics, const WorldParams& base) {
  WorldParams w = base;
  w.dt = 1.0 / physics.rate;
  w.solver_iterations = static_cast<int>(physics.solver_iterations);
  w.solver_residual = physics.solver_residual;
  w.friction = physics.friction == "box"      ? WorldParams::Friction::box
               : physics.friction == "single" ? WorldParams::Friction::single
                                              : WorldParams::Friction::cone;
  return w;
}

SimRobot::SimRobot(World& world, const RobotProfile& profile, const SimRobotOptions& options)
    : world_(world), profile_(profile), firmware_(profile.firmware), motor_(profile.motor) {
  UrdfLoadOptions load;
  load.package_path = profile.package_path;
  UrdfModel model = load_urdf(profile.urdf, load);
  try {
    apply(model, options.body);
  } catch (const std::invalid_argument& e) {
    fail(profile, std::string("body variation: ") + e.what());
  }
  for (const auto& [key, value] :
       {std::pair<const char*, double>{"wheel_radius_scale", options.wheel_radius_scale},
        {"wheel_radius_scale_left", options.wheel_radius_scale_left},
        {"wheel_radius_scale_right", options.wheel_radius_scale_right},
        {"track_scale", options.track_scale}})
    if (!std::isfinite(value) || !(value > 0))
      fail(profile,
           std::string(key) + ": expected a finite number > 0, got " + std::to_string(value));
  const double side_scale[2] = {options.wheel_radius_scale * options.wheel_radius_scale_left,
                                options.wheel_radius_scale * options.wheel_radius_scale_right};
  // A profile built or changed in code may set only the single-joint names: when they disagree
  // with the list's first, the single name is what the caller meant.
  const std::vector<std::string>* lists[2] = {&profile.left_wheel_joints,
                                              &profile.right_wheel_joints};
  const std::string* singles[2] = {&profile.left_wheel_joint, &profile.right_wheel_joint};
  std::vector<std::string> fallback[2] = {{profile.left_wheel_joint}, {profile.right_wheel_joint}};
  for (int i = 0; i < 2; ++i)
    if (lists[i]->empty() || lists[i]->front() != *singles[i]) lists[i] = &fallback[i];
  if (options.track_scale != 1)
    for (int i = 0; i < 2; ++i)
      for (const std::string& name : *lists[i])
        if (const int j = model.joint_index(name); j >= 0)
          model.joints[j].origin.translation().y() *= options.track_scale;
  const auto rest = rest_frames(model);
  const std::string keys[2] = {"left_wheel_joint", "right_wheel_joint"};
  double base_height = 0;
  std::vector<int> wheel_links;      // the drive wheels' links
  std::vector<double> wheel_bottom;  // their lowest point's z in the root frame
  std::vector<std::string> all_names;
  double centre_y[2] = {0, 0};
  for (int i = 0; i < 2; ++i) {
    for (const std::string& name : *lists[i]) {
      const std::string where = keys[i] + " '" + name + "'";
      const int j = model.joint_index(name);
      if (j < 0) fail(profile, where + ": no such joint in " + profile.urdf.string());
      const UrdfJoint& joint = model.joints[j];
      if (joint.type != UrdfJoint::Type::Continuous)
        fail(profile, where + ": a drive wheel needs a continuous joint, this one is " +
                          (joint.type == UrdfJoint::Type::Fixed      ? "fixed"
                           : joint.type == UrdfJoint::Type::Revolute ? "revolute"
                                                                     : "prismatic"));
      for (const auto& other : all_names)
        if (other == name) fail(profile, "left and right wheel joints are the same joint");
      all_names.push_back(name);
      const Eigen::Isometry3d& wheel = rest[joint.child];
      const Eigen::Vector3d axis = wheel.linear() * joint.axis;  // in the root (body) frame
      if (std::abs(axis.y()) < 0.99)
        fail(profile, where + ": axis is not lateral (body y) at rest; not a drive wheel");
      const double sign = axis.y() > 0 ? 1.0 : -1.0;  // + about +y rolls forward on a floor below
      // The wheel's radius and centre: its cylinder (or sphere) collision.
      UrdfLink& link = model.links[joint.child];
      bool found = false;
      for (UrdfCollision& c : link.collisions) {
        const Eigen::Isometry3d f = wheel * c.origin;
        const bool cylinder = c.geometry.type == Geometry::Type::Cylinder &&
                              std::abs(f.linear().col(2).dot(axis)) > 1 - 1e-6;
        if (cylinder || c.geometry.type == Geometry::Type::Sphere) {
          if (const double scale = side_scale[i]; scale != 1) {
            // The tyre visual of the same radius follows, so a render shows the wheel that rolls.
            for (UrdfVisual& v : link.visuals)
              if (v.geometry.type == c.geometry.type && v.geometry.size.x() == c.geometry.size.x())
                v.geometry.size.head<2>() *= scale;
            if (c.geometry.type == Geometry::Type::Sphere)
              c.geometry.size *= scale;
            else
              c.geometry.size.head<2>() *= scale;
          }
          if (joints_[i].empty())
            radius_[i] = c.geometry.size.x(), centre_y[i] = f.translation().y();
          base_height = std::max(base_height, c.geometry.size.x() - f.translation().z());
          wheel_links.push_back(joint.child);
          wheel_bottom.push_back(f.translation().z() - c.geometry.size.x());
          if ((i == 0) != (f.translation().y() > 0))
            fail(profile, where + ": the wheel is on the " + (i == 0 ? "right" : "left") +
                              " side (body y " + std::to_string(f.translation().y()) + " m)");
          found = true;
          break;
        }
      }
      if (!found)
        fail(profile, where + ": link '" + link.name +
                          "' has no cylinder (about the axis) or sphere collision to roll on");
      joints_[i].push_back(j);
      signs_[i].push_back(sign);
    }
  }
  separation_ = std::abs(centre_y[0] - centre_y[1]);
  base_height =
      check_stance(model, rest, profile, all_names, wheel_links, wheel_bottom, base_height);

  MultiBodyOptions mb;
  mb.base_pose = Eigen::Isometry3d::Identity();
  mb.base_pose.translation() = Eigen::Vector3d(options.start.x, options.start.y, base_height);
  mb.base_pose.linear() =
      Eigen::AngleAxisd(options.start.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  mb.friction = options.tyre_friction;
  mb.rolling_friction = options.rolling_friction;
  mb.joint_friction = options.joint_friction;
  if (profile.physics.contact_threshold > 0)
    mb.contact_threshold = profile.physics.contact_threshold;
  for (const auto& [link, c] : profile.contact)
    mb.link_contact[link] = {c.friction, c.rolling_friction, c.restitution, c.stiffness, c.damping};
  if (profile.physics.wheel_contact == "sphere") spheres_for_wheels(model);
  if (profile.physics.caster_friction == "torque") {
    // Each non-drive joint's Coulomb friction as a torque saturating from a viscous slope of
    // half the joint's inertia per step: explicit, so the slope must stay under 2 I / dt.
    for (size_t j = 0; j < model.joints.size(); ++j) {
      const UrdfJoint& joint = model.joints[j];
      if (joint.type == UrdfJoint::Type::Fixed ||
          std::find(all_names.begin(), all_names.end(), joint.name) != all_names.end())
        continue;
      const auto it = options.joint_friction.find(joint.name);
      const double f = it != options.joint_friction.end() ? it->second : joint.friction;
      if (!(f > 0)) continue;
      const double inertia = inertia_about(model, rest, static_cast<int>(j));
      joint_friction_.push_back({static_cast<int>(j), f, 0.5 * inertia / world.dt()});
      mb.joint_friction[joint.name] = 0;  // no joint-motor row
    }
  }
  // Rotor inertia reflected through the gearbox, added to each wheel about its axis (Bullet's
  // multibody has no joint armature; the result is the same for the wheel's spin).
  for (const auto& n : all_names) mb.joint_armature[n] = motor_.reflected_inertia();
  body_ = std::make_unique<UrdfMultiBody>(world, std::move(model), mb);

  const double servo_period = firmware_.servo_period();
  servo_every_ = std::llround(servo_period / world.dt());
  const bool whole = servo_every_ >= 1 && std::abs(static_cast<double>(servo_every_) * world.dt() -
                                                   servo_period) <= 1e-9 * servo_period;
  if (!whole && world.dt() > servo_period * (1 + 1e-9))
    fail(profile, "firmware.servo_rate " + std::to_string(profile.firmware.servo_rate) +
                      " Hz: the servo period must be at least one physics step of " +
                      std::to_string(world.dt()) + " s");

  pre_hook_ = world_.add_pre_step([this](std::int64_t) { apply_torques(); });
  if (whole) {
    post_hook_ = world_.add_post_step([this](std::int64_t step) {
      if (step % servo_every_ == 0) servo(static_cast<double>(step) * world_.dt());
    });
  } else {
    // A physics step that does not divide the servo period (333 or 500 Hz against 200 Hz): each
    // servo tick runs after the first step that ends at or after it, on the tick's own time (the
    // firmware's clock), with the encoders of that step: up to one step of sampling delay.
    post_hook_ = world_.add_post_step([this, servo_period](std::int64_t step) {
      const auto due = static_cast<std::int64_t>(
          std::floor(static_cast<double>(step) * world_.dt() / servo_period + 1e-9));
      if (due > servo_ticks_) {
        servo_ticks_ = due;
        servo(static_cast<double>(due) * servo_period);
      }
    });
  }
}

SimRobot::~SimRobot() {
  world_.remove_hook(pre_hook_);
  world_.remove_hook(post_hook_);
}

void SimRobot::apply_joint_friction() {
  for (const JointFriction& j : joint_friction_) {
    const double w = body_->joint_velocity(j.joint);
    body_->add_joint_torque(j.joint, -std::clamp(j.viscous * w, -j.friction, j.friction));
  }
}

void SimRobot::apply_torques() {
  apply_joint_friction();
  const double duty[2] = {duty_.left, duty_.right};
  for (int i = 0; i < 2; ++i)
    for (size_t k = 0; k < joints_[i].size(); ++k) {
      const double speed = signs_[i][k] * body_->joint_velocity(joints_[i][k]);
      const Motor::Output out = motor_.torque(duty[i], speed);
      if (k == 0) out_[i] = out;  // the side's first motor is the one reported
      body_->add_joint_torque(joints_[i][k], signs_[i][k] * out.torque);
    }
}

void SimRobot::servo(double time) {
  duty_ = firmware_.servo(time, encoders());
}

EncoderCounts SimRobot::encoders() const {
  const double per_rad = profile_.firmware.encoder_ticks_per_rev / (2 * std::numbers::pi);
  auto ticks = [&](int i) {
    double angle = 0;
    for (size_t k = 0; k < joints_[i].size(); ++k)
      angle += signs_[i][k] * body_->joint_position(joints_[i][k]);
    return static_cast<std::int64_t>(
        std::floor(angle / static_cast<double>(joints_[i].size()) * per_rad));
  };
  return {ticks(0), ticks(1)};
}

double SimRobot::wheel_speed_left() const {
  return signs_[0][0] * body_->joint_velocity(joints_[0][0]);
}
double SimRobot::wheel_speed_right() const {
  return signs_[1][0] * body_->joint_velocity(joints_[1][0]);
}

Pose2 SimRobot::true_pose() const {
  const Eigen::Isometry3d t = body_->base_pose();
  return {t.translation().x(), t.translation().y(), std::atan2(t.linear()(1, 0), t.linear()(0, 0))};
}

Twist2 SimRobot::true_twist() const {
  const Eigen::Isometry3d t = body_->base_pose();
  const Eigen::Vector3d v = body_->base_linear_velocity();
  const Eigen::Vector3d w = body_->base_angular_velocity();
  return {t.linear().col(0).dot(v), w.z()};
}

}  // namespace tracklab
