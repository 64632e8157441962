#include "sim/physics/obstacles.hpp"

#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <string>

#include "sim/physics/world.hpp"

namespace tracklab {

struct ObstacleField::Impl {
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;
};

ObstacleField::ObstacleField(World& world, std::vector<Obstacle> obstacles)
    : world_(world), obstacles_(std::move(obstacles)), impl_(std::make_unique<Impl>()) {
  for (std::size_t i = 0; i < obstacles_.size(); ++i)
    validate(obstacles_[i], "obstacle " + std::to_string(i + 1));
  for (const Obstacle& o : obstacles_) {
    std::unique_ptr<btCollisionShape> shape;
    if (o.shape == Obstacle::Shape::Box)
      shape = std::make_unique<btBoxShape>(btVector3(o.length / 2, o.width / 2, o.height / 2));
    else
      shape = std::make_unique<btCylinderShapeZ>(btVector3(o.radius, o.radius, o.height / 2));
    auto obj = std::make_unique<btCollisionObject>();
    obj->setCollisionShape(shape.get());
    btTransform tf;
    tf.setIdentity();
    tf.setOrigin(btVector3(o.x, o.y, o.height / 2));
    tf.setRotation(btQuaternion(btVector3(0, 0, 1), o.yaw));
    obj->setWorldTransform(tf);
    obj->setFriction(0.5);  // painted wall against a plastic bumper: sliding, not gripping
    obj->setRestitution(0);
    obj->setCollisionFlags(btCollisionObject::CF_STATIC_OBJECT);
    // Static like the floor (no static-static pairs), plus the bit rays look for.
    world_.bullet().addCollisionObject(
        obj.get(), btBroadphaseProxy::StaticFilter | kObstacleFilter,
        btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    impl_->shapes.push_back(std::move(shape));
    impl_->objects.push_back(std::move(obj));
  }
}

ObstacleField::~ObstacleField() {
  for (auto& o : impl_->objects) world_.bullet().removeCollisionObject(o.get());
}

std::vector<Eigen::Vector3d> obstacle_contacts(World& world, const btMultiBody& body) {
  std::vector<Eigen::Vector3d> pts;
  btDispatcher* d = world.bullet().getDispatcher();
  auto is_obstacle = [](const btCollisionObject* o) {
    const btBroadphaseProxy* p = o->getBroadphaseHandle();
    return p && (p->m_collisionFilterGroup & kObstacleFilter);
  };
  auto is_ours = [&](const btCollisionObject* o) {
    const auto* c = btMultiBodyLinkCollider::upcast(o);
    return c && c->m_multiBody == &body;
  };
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* m = d->getManifoldByIndexInternal(i);
    const btCollisionObject* a = m->getBody0();
    const btCollisionObject* b = m->getBody1();
    bool ab = is_obstacle(a) && is_ours(b), ba = is_obstacle(b) && is_ours(a);
    if (!ab && !ba) continue;
    for (int k = 0; k < m->getNumContacts(); ++k) {
      const btManifoldPoint& p = m->getContactPoint(k);
      if (p.getDistance() > 0.001) continue;
      const btVector3& w = ab ? p.getPositionWorldOnB() : p.getPositionWorldOnA();
      pts.emplace_back(w.x(), w.y(), w.z());
    }
  }
  return pts;
}

}  // namespace tracklab
