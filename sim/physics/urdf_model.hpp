// A URDF as a validated description (UrdfModel), parsed with urdfdom and checked without any
// physics engine: any tree-shaped URDF with fixed, continuous, revolute and prismatic joints and
// box/cylinder/sphere/mesh collisions; a closed chain (a link with two parents) is refused, since
// a tree walk would load it twice. sim/physics/urdf_multibody.hpp builds it in Bullet.
#pragma once

#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace tracklab {

// A primitive in its own frame; a URDF cylinder's axis is its z.
struct Geometry {
  enum class Type { Box, Cylinder, Sphere, Mesh };
  Type type = Type::Box;
  // box: edge lengths; cylinder: (radius, radius, length); sphere: (r, r, r); mesh: scale.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::string mesh;  // mesh file, resolved (package://, file://, relative) to an absolute path
};

// A link's contact material against what it touches; unset values fall back to the multibody's
// (MultiBodyOptions). Bullet combines friction and restitution by product with the other
// object's, rolling friction as Bullet does (mine x its friction + its x my friction).
struct ContactParams {
  std::optional<double> friction;          // Coulomb coefficient; gazebo: the smaller of mu1, mu2
  std::optional<double> rolling_friction;  // m, lever arm of the rolling-resistance torque
  std::optional<double> restitution;       // 0..1
  std::optional<double> stiffness;         // N/m, contact spring; gazebo kp
  std::optional<double> damping;           // N s/m, contact damper; gazebo kd (needs stiffness)
  bool empty() const { return !friction && !rolling_friction && !restitution && !stiffness; }
  // `over` wins field by field.
  ContactParams merged(const ContactParams& over) const;
};

struct UrdfVisual {
  Geometry geometry;
  Eigen::Vector4d rgba{0.7, 0.7, 0.7, 1.0};  // the material's colour, grey without one
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
};

struct UrdfCollision {
  Geometry geometry;
  // A mesh collision: its vertices, scaled, in the collision frame (the convex hull's points).
  std::vector<Eigen::Vector3d> points;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
};

struct UrdfLink {
  std::string name;
  int parent_joint = -1;  // index into UrdfModel::joints; -1 for the root
  bool has_inertial = false;
  double mass = 0;                                                    // kg
  Eigen::Isometry3d inertial_origin = Eigen::Isometry3d::Identity();  // in the link frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // kg m^2 about the COM, inertial frame
  std::vector<UrdfVisual> visuals;
  std::vector<UrdfCollision> collisions;
  ContactParams contact;  // from the URDF's <gazebo reference="LINK"> block (mu1, mu2, kp, kd)
};

struct UrdfJoint {
  enum class Type { Fixed, Continuous, Revolute, Prismatic };
  std::string name;
  Type type = Type::Fixed;
  int parent = -1, child = -1;  // link indices
  // Joint frame in the parent link's frame; the child link's frame at q = 0.
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit, in the joint frame
  double lower = 0, upper = 0;                      // rad or m (revolute, prismatic)
  double damping = 0, friction = 0;                 // <dynamics>: N m s/rad, N m (or N s/m, N)
};

struct UrdfModel {
  std::string name;
  std::filesystem::path file;
  std::vector<UrdfLink> links;  // links[0] is the root; every parent comes before its children
  std::vector<UrdfJoint> joints;
  int link_index(const std::string& name) const;   // -1 if absent
  int joint_index(const std::string& name) const;  // -1 if absent
  double total_mass() const;                       // kg, sum of the links' masses
};

// Where meshes are looked for.
struct UrdfLoadOptions {
  // Folders for package://NAME/... URIs, searched before ROS_PACKAGE_PATH's (--package-path).
  std::vector<std::filesystem::path> package_path;
};

// Parses and validates; throws std::runtime_error "FILE: ..." (urdfdom's own message on a parse
// error; link or joint name on bad mass, inertia, geometry, limits or a non-finite number; both
// joints of a link with two parents, the links of a closed chain off the root's tree; a xacro
// file, with how to expand it; a mesh that cannot be found or read, naming the link).
UrdfModel load_urdf(const std::filesystem::path& file, const UrdfLoadOptions& options = {});
// The same on URDF text; `file` names it in errors and becomes UrdfModel::file (the fuzz entry);
// relative mesh names are resolved against its folder.
UrdfModel parse_urdf(const std::string& xml, const std::filesystem::path& file,
                     const UrdfLoadOptions& options = {});

// Robot-to-robot variation of a body's inertial properties, applied to a loaded model.
struct BodyVariation {
  // Every link's mass and inertia tensor together: a uniformly denser robot of the same shape,
  // radii of gyration kept (a heavier body with the old tensor would be a different shape).
  double mass_scale = 1;
  double inertia_scale = 1;  // every link's tensor on top: mass spread wider (> 1) or tighter
  double payload_mass = 0;   // kg, a point mass rigidly fixed to the root link
  Eigen::Vector3d payload_position = Eigen::Vector3d::Zero();  // m, in the root link's frame
  bool operator==(const BodyVariation&) const = default;
};

// Whether an inertia tensor is symmetric positive definite (a body Bullet can integrate).
bool positive_definite(const Eigen::Matrix3d& inertia);

// Scales every link with an <inertial> and adds the payload as a fixed child link of the root
// ("payload": a mass, no geometry), so the multibody merges it into the root body with the
// parallel-axis theorem like any fixed link. Throws std::invalid_argument naming the field for a
// scale that is not finite and > 0, or a payload mass < 0 or position not finite.
void apply(UrdfModel& model, const BodyVariation& variation);

}  // namespace tracklab
