# Bullet world, URDF loader, simulated robot and the sim backend: the only layer with Bullet.
add_library(tracklab_physics STATIC world.cpp urdf_loader.cpp sim_robot.cpp sim_backend.cpp
  obstacles.cpp sonar.cpp)
target_link_libraries(tracklab_physics
  PUBLIC tracklab_robot Eigen3::Eigen PkgConfig::BULLET
  PRIVATE PkgConfig::URDFDOM)
