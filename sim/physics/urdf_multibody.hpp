// A UrdfModel (sim/physics/urdf_model.hpp) instantiated in a World as one Featherstone
// btMultiBody, its colliders, joint limits and joint friction.
#pragma once

#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sim/physics/urdf_model.hpp"

class btMultiBody;

namespace tracklab {

class World;

// How a URDF becomes a multibody.
struct MultiBodyOptions {
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();  // root link frame in the world
  bool fixed_base = false;
  double friction = 1.0;            // each collider's coefficient (Bullet multiplies the floor's)
  double rolling_friction = 0.0;    // m; see FloorParams
  double spinning_friction = 0.0;   // m
  double collision_margin = 0.001;  // m, Bullet's shape margin for boxes and cylinders
  // m: manifold points farther apart than this get no solver rows; Bullet's default is all.
  double contact_threshold = std::numeric_limits<double>::infinity();
  // Cylinders spinning about their own axis on a continuous or revolute joint are wheels: give
  // them a round tyre cross-section (margin = half width) so the contact stays in the mid-plane.
  bool round_tyres = true;
  // N m or N by joint name (Coulomb); overrides the URDF's <dynamics friction>.
  std::map<std::string, double> joint_friction;
  std::map<std::string, double> joint_armature;  // kg m^2 (or kg) added about the joint axis
  // Contact material by link name, over the URDF's own (UrdfLink::contact) field by field.
  std::map<std::string, ContactParams> link_contact;
};

// A UrdfModel living in a World as one btMultiBody. Fixed joints are merged into their parent
// body (Bullet then steps only movable joints); every URDF link keeps its own pose.
class UrdfMultiBody {
 public:
  UrdfMultiBody(World& world, UrdfModel model, const MultiBodyOptions& options = {});
  ~UrdfMultiBody();  // removes everything it added from the world
  UrdfMultiBody(const UrdfMultiBody&) = delete;
  UrdfMultiBody& operator=(const UrdfMultiBody&) = delete;

  const UrdfModel& model() const { return model_; }
  btMultiBody& multibody() { return *body_; }
  const btMultiBody& multibody() const { return *body_; }
  double mass() const;  // kg, as Bullet holds it (merged bodies, armature excluded)

  // Movable joints by URDF joint index; throw for a fixed joint or a bad index.
  double joint_position(int joint) const;           // rad or m
  double joint_velocity(int joint) const;           // rad/s or m/s
  void add_joint_torque(int joint, double effort);  // N m or N, for the coming step only
  void set_joint_state(int joint, double position, double velocity);  // teleport (tests, reset)
  int bullet_link(int joint) const;  // btMultiBody link index driven by the joint

  Eigen::Isometry3d link_pose(int link) const;  // world pose of the URDF link frame
  Eigen::Isometry3d base_pose() const { return link_pose(0); }
  Eigen::Vector3d base_linear_velocity() const;   // m/s, world frame, at the root link's origin
  Eigen::Vector3d base_angular_velocity() const;  // rad/s, world frame

  // A visual with its world pose now, for the renderer.
  struct PlacedVisual {
    int link;
    const UrdfVisual* visual;
    Eigen::Isometry3d pose;  // world pose of the visual's frame
  };
  std::vector<PlacedVisual> visuals() const;

  // URDF links (indices, ascending) with a contact point within `distance` m of another object
  // (the floor) after the last step.
  std::vector<int> links_in_contact(double distance = 1e-3) const;
  // The contact material each link's colliders use (the options' and the URDF's merged).
  ContactParams link_contact(int link) const;

 private:
  struct Impl;
  World& world_;
  UrdfModel model_;
  std::unique_ptr<btMultiBody> body_;
  std::unique_ptr<Impl> impl_;
  // Takes out of the world whatever this body put in: the destructor's work, and a constructor's
  // that fails half-way (nothing may stay registered with the world once this object is gone).
  void detach() noexcept;
  // The constructor's part after the btMultiBody is allocated: links, colliders, constraints.
  void build(const MultiBodyOptions& options);
};

}  // namespace tracklab
