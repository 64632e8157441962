# Bullet world, URDF loader, simulated robot and the sim backend: the only layer with Bullet.
# assimp: collision meshes as convex hulls; tinyxml (urdfdom's own parser): <gazebo> blocks.
if(NOT TARGET PkgConfig::ASSIMP)
  pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET GLOBAL assimp)
endif()
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
add_library(tracklab_physics STATIC world.cpp urdf_model.cpp urdf_multibody.cpp sim_robot.cpp
  sim_backend.cpp
  mesh.cpp robot_setup.cpp obstacles.cpp sonar.cpp)
target_link_libraries(tracklab_physics
  PUBLIC tracklab_robot Eigen3::Eigen PkgConfig::BULLET
  PRIVATE PkgConfig::URDFDOM PkgConfig::ASSIMP PkgConfig::TINYXML)
