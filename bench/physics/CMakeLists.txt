# Physics cost against the physics tests' accuracy figures, per configuration; with
# MuJoCo (Debian libmujoco-dev, optional: not in install-deps) the same figures from a MuJoCo model.
add_executable(bench_physics_accuracy bench_physics_accuracy.cpp)
target_link_libraries(bench_physics_accuracy PRIVATE tracklab_session tracklab_experiment
  tracklab_physics)
target_compile_definitions(bench_physics_accuracy PRIVATE TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  TRACKLAB_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(bench_physics_accuracy tracklab_controllers)
find_path(TRACKLAB_MUJOCO_INCLUDE mujoco/mujoco.h)
find_library(TRACKLAB_MUJOCO_LIB mujoco)
if(TRACKLAB_MUJOCO_INCLUDE AND TRACKLAB_MUJOCO_LIB)
  target_include_directories(bench_physics_accuracy SYSTEM PRIVATE ${TRACKLAB_MUJOCO_INCLUDE})
  target_link_libraries(bench_physics_accuracy PRIVATE ${TRACKLAB_MUJOCO_LIB})
  target_compile_definitions(bench_physics_accuracy PRIVATE TRACKLAB_HAVE_MUJOCO=1)
else()
  message(STATUS "MuJoCo not found: bench_physics_accuracy compares Bullet configurations only")
endif()
