#include "sim/physics/urdf_multibody.hpp"

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "sim/core/format.hpp"
#include "sim/physics/mesh.hpp"
#include "sim/physics/world.hpp"

namespace tracklab {

namespace {

[[noreturn]] void fail(const std::filesystem::path& file, const std::string& what) {
  throw std::runtime_error(file.string() + ": " + what);
}

}  // namespace

namespace {

btVector3 bt(const Eigen::Vector3d& v) {
  return btVector3(v.x(), v.y(), v.z());
}
Eigen::Vector3d eig(const btVector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

btQuaternion bt_quat(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}

btTransform bt(const Eigen::Isometry3d& t) {
  return btTransform(bt_quat(t.linear()), bt(Eigen::Vector3d(t.translation())));
}

Eigen::Isometry3d eig(const btTransform& t) {
  const btQuaternion q = t.getRotation();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).toRotationMatrix();
  out.translation() = eig(t.getOrigin());
  return out;
}

// A collision mesh as Bullet's convex hull of its vertices (a wheel or caster mesh is convex
// enough; a concave body would need a decomposition that no published diff-drive URDF needs).
std::unique_ptr<btConvexInternalShape> make_hull(const std::vector<Eigen::Vector3d>& points) {
  auto hull = std::make_unique<btConvexHullShape>();
  for (const auto& p : points) hull->addPoint(bt(p), false);
  hull->recalcLocalAabb();
  hull->optimizeConvexHull();
  return hull;
}

// Each collider's compound children: which URDF link each came from and its contact material.
// The collider's user pointer points here, for the contact callback and links_in_contact().
struct ColliderMaterial {
  std::vector<int> child_link;
  std::vector<ContactParams> child;
};

// Bullet asks this for every new or refreshed contact point of a collider flagged
// CF_CUSTOM_MATERIAL_CALLBACK (only those with a link's own material): the compound child's
// material replaces the collider's, combined with the other object's as Bullet combines them.
void apply_material(btManifoldPoint& cp, const btCollisionObject* self, int index,
                    const btCollisionObject* other) {
  if (!(self->getCollisionFlags() & btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK)) return;
  const auto* m = static_cast<const ColliderMaterial*>(self->getUserPointer());
  if (!m || index < 0 || index >= static_cast<int>(m->child.size())) return;
  const ContactParams& c = m->child[index];
  const double f = c.friction.value_or(self->getFriction());
  const double rf = c.rolling_friction.value_or(self->getRollingFriction());
  const double e = c.restitution.value_or(self->getRestitution());
  constexpr double kMax = 10;  // Bullet's own clamp (btManifoldResult MAX_FRICTION)
  cp.m_combinedFriction = std::clamp(f * other->getFriction(), -kMax, kMax);
  cp.m_combinedRollingFriction =
      std::clamp(rf * other->getFriction() + other->getRollingFriction() * f, -kMax, kMax);
  cp.m_combinedRestitution = e * other->getRestitution();
  if (c.stiffness) {
    cp.m_combinedContactStiffness1 = *c.stiffness;
    cp.m_combinedContactDamping1 = c.damping.value_or(0);
    cp.m_contactPointFlags |= BT_CONTACT_FLAG_CONTACT_STIFFNESS_DAMPING;
  }
}

bool contact_added(btManifoldPoint& cp, const btCollisionObjectWrapper* w0, int, int i0,
                   const btCollisionObjectWrapper* w1, int, int i1) {
  apply_material(cp, w0->getCollisionObject(), i0, w1->getCollisionObject());
  apply_material(cp, w1->getCollisionObject(), i1, w0->getCollisionObject());
  return true;
}

// Every link's material: the URDF's <gazebo> values under the options' (the profile's), checked.
std::vector<ContactParams> link_materials(const UrdfModel& model, const MultiBodyOptions& options,
                                          const std::filesystem::path& file) {
  for (const auto& [name, c] : options.link_contact)
    if (model.link_index(name) < 0)
      throw std::runtime_error(file.string() + ": contact material for link '" + name +
                               "': no such link");
  std::vector<ContactParams> out;
  for (const UrdfLink& link : model.links) {
    ContactParams c = link.contact;
    if (auto it = options.link_contact.find(link.name); it != options.link_contact.end())
      c = c.merged(it->second);
    auto check = [&](const std::optional<double>& v, const char* key, double hi) {
      if (v && !(std::isfinite(*v) && *v >= 0 && *v <= hi))
        throw std::runtime_error(file.string() + ": link '" + link.name + "' contact " + key +
                                 ": expected a finite number in [0, " + format_number(hi) +
                                 "], got " + format_number(*v));
    };
    check(c.friction, "friction", 10);
    check(c.rolling_friction, "rolling_friction", 1);
    check(c.restitution, "restitution", 1);
    check(c.stiffness, "stiffness", 1e12);
    check(c.damping, "damping", 1e9);
    if (c.stiffness && !(*c.stiffness > 0))
      throw std::runtime_error(file.string() + ": link '" + link.name +
                               "' contact stiffness: expected a number > 0");
    out.push_back(c);
  }
  return out;
}

// Installed before main (Bullet's hook is one global pointer), so no thread ever sees it change;
// it acts only on flagged colliders, so robots without link materials step exactly as before.
const bool contact_callback_installed = [] {
  gContactAddedCallback = &contact_added;
  return true;
}();

}  // namespace

// One rigid body of the multibody: a movable-jointed link plus everything fixed to it.
struct Body {
  int root_link = 0;
  int parent_body = -1;  // -1 for the base
  int joint = -1;        // URDF joint into root_link, -1 for the base
  double mass = 0;
  Eigen::Isometry3d com =
      Eigen::Isometry3d::Identity();                    // principal inertial frame, root-link frame
  Eigen::Vector3d principal = Eigen::Vector3d::Zero();  // principal moments, kg m^2
};

struct UrdfMultiBody::Impl {
  std::vector<Body> bodies;                     // bodies[0] is the base; Bullet link = index - 1
  std::vector<int> link_body;                   // URDF link -> body
  std::vector<Eigen::Isometry3d> link_in_body;  // URDF link frame in its body's root-link frame
  std::vector<int> joint_bullet;                // URDF joint -> Bullet link, -1 if fixed
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<std::pair<int, double>> damping;               // Bullet link, N m s/rad
  std::vector<std::unique_ptr<ColliderMaterial>> materials;  // per collider, same order
  std::vector<ContactParams> link_contact;                   // per URDF link, merged
  int hook = -1;
  mutable btAlignedObjectArray<btQuaternion> scratch_rot;
  mutable btAlignedObjectArray<btVector3> scratch_pos;

  Eigen::Isometry3d body_world(const btMultiBody& mb, int b) const {
    if (b == 0) return eig(mb.getBaseWorldTransform());
    return eig(mb.getLink(b - 1).m_cachedWorldTransform);
  }
};

UrdfMultiBody::UrdfMultiBody(World& world, UrdfModel model, const MultiBodyOptions& options)
    : world_(world), model_(std::move(model)), impl_(std::make_unique<Impl>()) {
  const auto& file = model_.file;
  Impl& im = *impl_;
  const size_t nl = model_.links.size();
  im.link_body.assign(nl, -1);
  im.link_in_body.assign(nl, Eigen::Isometry3d::Identity());
  im.joint_bullet.assign(model_.joints.size(), -1);

  for (const auto& [name, v] : options.joint_friction)
    if (model_.joint_index(name) < 0 || !std::isfinite(v) || v < 0)
      fail(file, "joint friction for '" + name + "': no such joint or not a finite value >= 0");
  for (const auto& [name, v] : options.joint_armature) {
    int j = model_.joint_index(name);
    if (j < 0 || model_.joints[j].type == UrdfJoint::Type::Fixed ||
        model_.joints[j].type == UrdfJoint::Type::Prismatic || !std::isfinite(v) || v < 0)
      fail(file, "armature for '" + name + "': needs a rotating joint and a finite value >= 0");
  }
  // Checked before anything is allocated or put in the world: nothing to take back on a refusal.
  im.link_contact = link_materials(model_, options, file);

  // Group links into bodies (parents come first in model_.links, so one pass suffices).
  for (size_t l = 0; l < nl; ++l) {
    const UrdfLink& link = model_.links[l];
    if (link.parent_joint < 0 || model_.joints[link.parent_joint].type != UrdfJoint::Type::Fixed) {
      Body b;
      b.root_link = static_cast<int>(l);
      b.joint = link.parent_joint;
      if (b.joint >= 0) {
        const int parent_link = model_.joints[b.joint].parent;
        b.parent_body = im.link_body[parent_link];
      }
      im.link_body[l] = static_cast<int>(im.bodies.size());
      im.bodies.push_back(b);
    } else {
      const UrdfJoint& j = model_.joints[link.parent_joint];
      im.link_body[l] = im.link_body[j.parent];
      im.link_in_body[l] = im.link_in_body[j.parent] * j.origin;
    }
  }
  for (size_t b = 1; b < im.bodies.size(); ++b)
    im.joint_bullet[im.bodies[b].joint] = static_cast<int>(b) - 1;

  // Mass properties of each body about its own centre of mass, in its root-link frame.
  for (size_t bi = 0; bi < im.bodies.size(); ++bi) {
    Body& b = im.bodies[bi];
    double mass = 0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for (size_t l = 0; l < nl; ++l) {
      if (im.link_body[l] != static_cast<int>(bi) || !model_.links[l].has_inertial) continue;
      const UrdfLink& link = model_.links[l];
      mass += link.mass;
      moment += link.mass * (im.link_in_body[l] * link.inertial_origin).translation();
    }
    const std::string where = "link '" + model_.links[b.root_link].name + "'";
    if (mass <= 0)
      fail(file, where + ": a moving body needs mass (no <inertial> on it or its fixed children)");
    const Eigen::Vector3d c = moment / mass;
    Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
    for (size_t l = 0; l < nl; ++l) {
      if (im.link_body[l] != static_cast<int>(bi) || !model_.links[l].has_inertial) continue;
      const UrdfLink& link = model_.links[l];
      const Eigen::Isometry3d f = im.link_in_body[l] * link.inertial_origin;
      const Eigen::Vector3d d = f.translation() - c;
      inertia += f.linear() * link.inertia * f.linear().transpose() +
                 link.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    }
    if (b.joint >= 0) {
      auto it = options.joint_armature.find(model_.joints[b.joint].name);
      // The root-link frame is the joint frame, so the axis is the joint's own.
      if (it != options.joint_armature.end()) {
        const Eigen::Vector3d& a = model_.joints[b.joint].axis;
        inertia += it->second * a * a.transpose();
      }
    }
    inertia = 0.5 * (inertia + inertia.transpose());
    if (!positive_definite(inertia)) fail(file, where + ": inertia is not positive definite");
    b.mass = mass;
    b.com = Eigen::Isometry3d::Identity();
    b.com.translation() = c;
    const bool diagonal = inertia(0, 1) == 0 && inertia(0, 2) == 0 && inertia(1, 2) == 0;
    if (diagonal) {
      b.principal = inertia.diagonal();
    } else {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia);
      Eigen::Matrix3d v = es.eigenvectors();
      if (v.determinant() < 0) v.col(2) = -v.col(2);  // a rotation, not a reflection
      b.principal = es.eigenvalues();
      b.com.linear() = v;
    }
  }

  // The multibody: Bullet's link frames are the bodies' principal inertial frames.
  const Body& base = im.bodies[0];
  const int nlinks = static_cast<int>(im.bodies.size()) - 1;
  // From here on the world holds parts of this body: a throw (an allocation) takes them out again
  // before it leaves the constructor, since no destructor will.
  body_ = std::make_unique<btMultiBody>(nlinks, base.mass, bt(base.principal), options.fixed_base,
                                        false);
  try {
    build(options);
  } catch (...) {
    detach();
    throw;
  }
}

void UrdfMultiBody::build(const MultiBodyOptions& options) {
  Impl& im = *impl_;
  const Body& base = im.bodies[0];
  const int nlinks = static_cast<int>(im.bodies.size()) - 1;
  const size_t nl = model_.links.size();
  body_->setBaseWorldTransform(bt(options.base_pose * base.com));
  for (int k = 0; k < nlinks; ++k) {
    const Body& b = im.bodies[k + 1];
    const Body& p = im.bodies[b.parent_body];
    const UrdfJoint& j = model_.joints[b.joint];
    const Eigen::Isometry3d joint_in_parent = im.link_in_body[j.parent] * j.origin;
    const Eigen::Isometry3d in_a = p.com.inverse() * joint_in_parent;  // joint in parent COM frame
    const Eigen::Isometry3d in_b = b.com.inverse();                    // joint in this COM frame
    const btQuaternion rot_parent_to_this = bt_quat(in_b.linear() * in_a.linear().transpose());
    const btVector3 axis = bt(Eigen::Vector3d(in_b.linear() * j.axis));
    const btVector3 pivot_in_parent = bt(Eigen::Vector3d(in_a.translation()));
    const btVector3 pivot_to_com = bt(Eigen::Vector3d(-in_b.translation()));
    if (j.type == UrdfJoint::Type::Prismatic)
      body_->setupPrismatic(k, b.mass, bt(b.principal), b.parent_body - 1, rot_parent_to_this, axis,
                            pivot_in_parent, pivot_to_com, true);
    else
      body_->setupRevolute(k, b.mass, bt(b.principal), b.parent_body - 1, rot_parent_to_this, axis,
                           pivot_in_parent, pivot_to_com, true);
  }
  body_->finalizeMultiDof();
  // Bullet's defaults damp every body by 4 % per second; physics here has no such loss.
  body_->setLinearDamping(0);
  body_->setAngularDamping(0);
  body_->setUseGyroTerm(true);
  body_->setCanSleep(false);
  body_->setHasSelfCollision(false);
  world_.bullet().addMultiBody(body_.get());

  // Colliders: one compound per body holding its links' primitives, in the body's COM frame.
  std::vector<std::unique_ptr<btCompoundShape>> compounds(im.bodies.size());
  std::vector<std::vector<int>> child_links(im.bodies.size());  // compound child -> URDF link
  // The collider's table of child links and materials; flagged for the callback if any is set.
  auto attach_materials = [&im](btMultiBodyLinkCollider& col, const std::vector<int>& links) {
    auto m = std::make_unique<ColliderMaterial>();
    m->child_link = links;
    bool any = false;
    for (int l : links) {
      m->child.push_back(im.link_contact[l]);
      any = any || !im.link_contact[l].empty();
    }
    col.setUserPointer(m.get());
    if (any)
      col.setCollisionFlags(col.getCollisionFlags() |
                            btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK);
    im.materials.push_back(std::move(m));
  };
  for (size_t l = 0; l < nl; ++l) {
    const int bi = im.link_body[l];
    const Body& b = im.bodies[bi];
    for (const UrdfCollision& c : model_.links[l].collisions) {
      const Eigen::Isometry3d local = b.com.inverse() * im.link_in_body[l] * c.origin;
      std::unique_ptr<btConvexInternalShape> shape;
      const Eigen::Vector3d& s = c.geometry.size;
      double margin = options.collision_margin;
      if (c.geometry.type == Geometry::Type::Box) {
        shape = std::make_unique<btBoxShape>(bt(Eigen::Vector3d(0.5 * s)));
        margin = std::min(margin, 0.2 * 0.5 * s.minCoeff());
      } else if (c.geometry.type == Geometry::Type::Cylinder) {
        shape = std::make_unique<btCylinderShapeZ>(btVector3(s.x(), s.x(), 0.5 * s.z()));
        margin = std::min(margin, 0.2 * std::min(s.x(), 0.5 * s.z()));
        const UrdfJoint* j = b.joint >= 0 ? &model_.joints[b.joint] : nullptr;
        if (options.round_tyres && j && j->type != UrdfJoint::Type::Prismatic && bi != 0) {
          // Cylinder axis and centre in the joint frame: a wheel if both lie on the joint axis.
          const Eigen::Isometry3d in_joint = im.link_in_body[l] * c.origin;
          const Eigen::Vector3d axis = in_joint.linear().col(2);
          const Eigen::Vector3d centre = in_joint.translation();
          const bool on_axis = (centre - centre.dot(j->axis) * j->axis).norm() < 1e-6;
          if (std::abs(axis.dot(j->axis)) > 1 - 1e-9 && on_axis)
            margin = std::min(0.5 * s.z(), 0.5 * s.x());
        }
      } else if (c.geometry.type == Geometry::Type::Mesh) {
        shape = make_hull(c.points);
      } else {
        shape = std::make_unique<btSphereShape>(s.x());  // its margin is its radius
      }
      if (c.geometry.type != Geometry::Type::Sphere) shape->setMargin(margin);
      if (!compounds[bi]) compounds[bi] = std::make_unique<btCompoundShape>(false);
      compounds[bi]->addChildShape(bt(local), shape.get());
      child_links[bi].push_back(static_cast<int>(l));
      im.shapes.push_back(std::move(shape));
    }
  }
  for (size_t bi = 0; bi < im.bodies.size(); ++bi) {
    if (!compounds[bi]) continue;
    const int link = static_cast<int>(bi) - 1;
    auto col = std::make_unique<btMultiBodyLinkCollider>(body_.get(), link);
    col->setCollisionShape(compounds[bi].get());
    col->setFriction(options.friction);
    col->setRollingFriction(options.rolling_friction);
    col->setSpinningFriction(options.spinning_friction);
    col->setRestitution(0);
    col->setContactProcessingThreshold(options.contact_threshold);
    attach_materials(*col, child_links[bi]);
    world_.bullet().addCollisionObject(col.get(), btBroadphaseProxy::DefaultFilter,
                                       btBroadphaseProxy::AllFilter);
    if (link < 0)
      body_->setBaseCollider(col.get());
    else
      body_->getLink(link).m_collider = col.get();
    im.colliders.push_back(std::move(col));
    im.shapes.push_back(std::move(compounds[bi]));
  }
  body_->forwardKinematics(im.scratch_rot, im.scratch_pos);
  body_->updateCollisionObjectWorldTransforms(im.scratch_rot, im.scratch_pos);

  // Joint limits, Coulomb friction (a zero-velocity motor whose impulse is capped at friction x dt)
  // and viscous damping (a torque each step).
  for (size_t ji = 0; ji < model_.joints.size(); ++ji) {
    const UrdfJoint& j = model_.joints[ji];
    const int link = im.joint_bullet[ji];
    if (link < 0) continue;
    if (j.type == UrdfJoint::Type::Revolute || j.type == UrdfJoint::Type::Prismatic) {
      auto c =
          std::make_unique<btMultiBodyJointLimitConstraint>(body_.get(), link, j.lower, j.upper);
      world_.bullet().addMultiBodyConstraint(c.get());
      im.constraints.push_back(std::move(c));
    }
    double friction = j.friction;
    if (auto it = options.joint_friction.find(j.name); it != options.joint_friction.end())
      friction = it->second;
    if (friction > 0) {
      auto c =
          std::make_unique<btMultiBodyJointMotor>(body_.get(), link, 0.0, friction * world_.dt());
      world_.bullet().addMultiBodyConstraint(c.get());
      im.constraints.push_back(std::move(c));
    }
    if (j.damping > 0) im.damping.emplace_back(link, j.damping);
  }
  if (!im.damping.empty()) {
    im.hook = world_.add_pre_step([this](std::int64_t) {
      for (const auto& [link, d] : impl_->damping)
        body_->addJointTorque(link, -d * body_->getJointVel(link));
    });
  }
}

UrdfMultiBody::~UrdfMultiBody() {
  detach();
}

void UrdfMultiBody::detach() noexcept {
  Impl& im = *impl_;
  if (im.hook >= 0) world_.remove_hook(im.hook);
  im.hook = -1;
  // Removing what was never added is a no-op in Bullet (each list is searched first).
  for (auto& c : im.constraints) world_.bullet().removeMultiBodyConstraint(c.get());
  for (auto& c : im.colliders) world_.bullet().removeCollisionObject(c.get());
  if (body_) world_.bullet().removeMultiBody(body_.get());
}

double UrdfMultiBody::mass() const {
  double m = body_->getBaseMass();
  for (int i = 0; i < body_->getNumLinks(); ++i) m += body_->getLinkMass(i);
  return m;
}

int UrdfMultiBody::bullet_link(int joint) const {
  if (joint < 0 || joint >= static_cast<int>(model_.joints.size()))
    fail(model_.file, "joint index " + std::to_string(joint) + " out of range");
  const int link = impl_->joint_bullet[joint];
  if (link < 0) fail(model_.file, "joint '" + model_.joints[joint].name + "' is fixed");
  return link;
}

double UrdfMultiBody::joint_position(int joint) const {
  return body_->getJointPos(bullet_link(joint));
}

double UrdfMultiBody::joint_velocity(int joint) const {
  return body_->getJointVel(bullet_link(joint));
}

void UrdfMultiBody::add_joint_torque(int joint, double effort) {
  body_->addJointTorque(bullet_link(joint), effort);
}

void UrdfMultiBody::set_joint_state(int joint, double position, double velocity) {
  const int link = bullet_link(joint);
  body_->setJointPos(link, position);
  body_->setJointVel(link, velocity);
  body_->forwardKinematics(impl_->scratch_rot, impl_->scratch_pos);
  body_->updateCollisionObjectWorldTransforms(impl_->scratch_rot, impl_->scratch_pos);
}

Eigen::Isometry3d UrdfMultiBody::link_pose(int link) const {
  if (link < 0 || link >= static_cast<int>(model_.links.size()))
    fail(model_.file, "link index " + std::to_string(link) + " out of range");
  const Impl& im = *impl_;
  const int b = im.link_body[link];
  if (b > 0) body_->forwardKinematics(im.scratch_rot, im.scratch_pos);  // refreshes the link cache
  return im.body_world(*body_, b) * im.bodies[b].com.inverse() * im.link_in_body[link];
}

Eigen::Vector3d UrdfMultiBody::base_linear_velocity() const {
  const Eigen::Isometry3d com = eig(body_->getBaseWorldTransform());
  const Eigen::Vector3d origin = base_pose().translation();
  return eig(body_->getBaseVel()) + eig(body_->getBaseOmega()).cross(origin - com.translation());
}

Eigen::Vector3d UrdfMultiBody::base_angular_velocity() const {
  return eig(body_->getBaseOmega());
}

std::vector<UrdfMultiBody::PlacedVisual> UrdfMultiBody::visuals() const {
  const Impl& im = *impl_;
  body_->forwardKinematics(im.scratch_rot, im.scratch_pos);
  std::vector<PlacedVisual> out;
  for (size_t l = 0; l < model_.links.size(); ++l) {
    const int b = im.link_body[l];
    const Eigen::Isometry3d link =
        im.body_world(*body_, b) * im.bodies[b].com.inverse() * im.link_in_body[l];
    for (const UrdfVisual& v : model_.links[l].visuals)
      out.push_back({static_cast<int>(l), &v, link * v.origin});
  }
  return out;
}

std::vector<int> UrdfMultiBody::links_in_contact(double distance) const {
  std::set<int> links;
  btDispatcher* d = world_.bullet().getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
    for (int side = 0; side < 2; ++side) {
      const btCollisionObject* o = side == 0 ? m->getBody0() : m->getBody1();
      const auto* mine = static_cast<const ColliderMaterial*>(o->getUserPointer());
      bool ours = false;
      for (const auto& c : impl_->colliders) ours = ours || c.get() == o;
      if (!ours || !mine) continue;
      for (int p = 0; p < m->getNumContacts(); ++p) {
        const btManifoldPoint& pt = m->getContactPoint(p);
        const int child = side == 0 ? pt.m_index0 : pt.m_index1;
        if (pt.getDistance() > distance) continue;
        if (child >= 0 && child < static_cast<int>(mine->child_link.size()))
          links.insert(mine->child_link[child]);
      }
    }
  }
  return {links.begin(), links.end()};
}

ContactParams UrdfMultiBody::link_contact(int link) const {
  if (link < 0 || link >= static_cast<int>(impl_->link_contact.size()))
    fail(model_.file, "link index " + std::to_string(link) + " out of range");
  return impl_->link_contact[link];
}

}  // namespace tracklab
