#include "physics/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "physics/world.hpp"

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
  UrdfModel model = load_urdf(profile.urdf);
  try {
    apply(model, options.body);
  } catch (const std::invalid_argument& e) {
    fail(profile, std::string("body variation: ") + e.what());
  }
  const double scale = options.wheel_radius_scale;
  if (!std::isfinite(scale) || !(scale > 0))
    fail(profile, "wheel_radius_scale: expected a finite number > 0, got " + std::to_string(scale));
  const auto rest = rest_frames(model);
  const std::string keys[2] = {"left_wheel_joint", "right_wheel_joint"};
  const std::string names[2] = {profile.left_wheel_joint, profile.right_wheel_joint};
  double base_height = 0;
  for (int i = 0; i < 2; ++i) {
    const std::string where = keys[i] + " '" + names[i] + "'";
    const int j = model.joint_index(names[i]);
    if (j < 0) fail(profile, where + ": no such joint in " + profile.urdf.string());
    const UrdfJoint& joint = model.joints[j];
    if (joint.type != UrdfJoint::Type::Continuous)
      fail(profile, where + ": a drive wheel needs a continuous joint, this one is " +
                        (joint.type == UrdfJoint::Type::Fixed      ? "fixed"
                         : joint.type == UrdfJoint::Type::Revolute ? "revolute"
                                                                   : "prismatic"));
    if (names[0] == names[1]) fail(profile, "left and right wheel joints are the same joint");
    const Eigen::Isometry3d& wheel = rest[joint.child];
    const Eigen::Vector3d axis = wheel.linear() * joint.axis;  // in the root (body) frame
    if (std::abs(axis.y()) < 0.99)
      fail(profile, where + ": axis is not lateral (body y) at rest; not a drive wheel");
    sign_[i] = axis.y() > 0 ? 1.0 : -1.0;  // + about +y rolls forward on a floor below
    // The wheel's radius and centre: its cylinder (or sphere) collision.
    UrdfLink& link = model.links[joint.child];
    bool found = false;
    for (UrdfCollision& c : link.collisions) {
      const Eigen::Isometry3d f = wheel * c.origin;
      const bool cylinder = c.geometry.type == Geometry::Type::Cylinder &&
                            std::abs(f.linear().col(2).dot(axis)) > 1 - 1e-6;
      if (cylinder || c.geometry.type == Geometry::Type::Sphere) {
        if (scale != 1) {
          // The tyre visual of the same radius follows, so a render shows the wheel that rolls.
          for (UrdfVisual& v : link.visuals)
            if (v.geometry.type == c.geometry.type && v.geometry.size.x() == c.geometry.size.x())
              v.geometry.size.head<2>() *= scale;
          if (c.geometry.type == Geometry::Type::Sphere)
            c.geometry.size *= scale;
          else
            c.geometry.size.head<2>() *= scale;
        }
        radius_[i] = c.geometry.size.x();
        base_height = std::max(base_height, radius_[i] - f.translation().z());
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
    joint_[i] = j;
  }

  MultiBodyOptions mb;
  mb.base_pose = Eigen::Isometry3d::Identity();
  mb.base_pose.translation() = Eigen::Vector3d(options.start.x, options.start.y, base_height);
  mb.base_pose.linear() =
      Eigen::AngleAxisd(options.start.theta, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  mb.friction = options.tyre_friction;
  mb.rolling_friction = options.rolling_friction;
  mb.joint_friction = options.joint_friction;
  if (profile.physics.wheel_contact == "sphere") spheres_for_wheels(model);
  if (profile.physics.caster_friction == "torque") {
    // Each non-drive joint's Coulomb friction as a torque saturating from a viscous slope of
    // half the joint's inertia per step: explicit, so the slope must stay under 2 I / dt.
    for (size_t j = 0; j < model.joints.size(); ++j) {
      const UrdfJoint& joint = model.joints[j];
      if (joint.type == UrdfJoint::Type::Fixed || joint.name == names[0] || joint.name == names[1])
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
  for (const auto& n : names) mb.joint_armature[n] = motor_.reflected_inertia();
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
  for (int i = 0; i < 2; ++i) {
    const double speed = sign_[i] * body_->joint_velocity(joint_[i]);
    out_[i] = motor_.torque(duty[i], speed);
    body_->add_joint_torque(joint_[i], sign_[i] * out_[i].torque);
  }
}

void SimRobot::servo(double time) {
  duty_ = firmware_.servo(time, encoders());
}

EncoderCounts SimRobot::encoders() const {
  const double per_rad = profile_.firmware.encoder_ticks_per_rev / (2 * std::numbers::pi);
  auto ticks = [&](int i) {
    return static_cast<std::int64_t>(
        std::floor(sign_[i] * body_->joint_position(joint_[i]) * per_rad));
  };
  return {ticks(0), ticks(1)};
}

double SimRobot::wheel_speed_left() const {
  return sign_[0] * body_->joint_velocity(joint_[0]);
}
double SimRobot::wheel_speed_right() const {
  return sign_[1] * body_->joint_velocity(joint_[1]);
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
