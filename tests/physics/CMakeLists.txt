tracklab_add_gtests(LIBS tracklab_physics
  TESTS physics_drive_test physics_identify_test physics_motor_test physics_urdf_test
        physics_variation_test physics_urdf_tree_test)
# Robots from published-style URDFs (meshes, gazebo materials, skid steer, stance).
tracklab_add_gtests(LIBS tracklab_physics TESTS physics_byo_robot_test)
# physics_identify_test runs the identification experiment on the Bullet robot.
target_link_libraries(physics_identify_test PRIVATE tracklab_experiment)
# The URDF loader's fuzz target, built and run the way tests/hardware's ARCOS receiver target is:
# straight with clang++ (libFuzzer needs clang), then a bounded run as a ctest, seeded with the
# shipped robots' URDFs and the small hand-written ones in urdf_fuzz_corpus/.
find_program(TRACKLAB_CLANGXX NAMES clang++ clang++-14)
if(TRACKLAB_CLANGXX)
  set(urdf_fuzz_bin ${CMAKE_BINARY_DIR}/urdf_fuzz)
  pkg_check_modules(urdf_fuzz_extra REQUIRED assimp tinyxml)  # meshes, <gazebo> blocks
  set(urdf_fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/urdf_fuzz.cpp
      ${CMAKE_SOURCE_DIR}/sim/physics/urdf_model.cpp ${CMAKE_SOURCE_DIR}/sim/physics/urdf_multibody.cpp
      ${CMAKE_SOURCE_DIR}/sim/physics/world.cpp
      ${CMAKE_SOURCE_DIR}/sim/physics/mesh.cpp
      ${CMAKE_SOURCE_DIR}/sim/core/format.cpp)
  # The libraries' headers as system headers: their own warnings are not ours to fix.
  get_target_property(urdf_fuzz_eigen Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
  list(TRANSFORM BULLET_INCLUDE_DIRS PREPEND "-isystem" OUTPUT_VARIABLE urdf_fuzz_bullet)
  add_custom_command(OUTPUT ${urdf_fuzz_bin}
    COMMAND ${TRACKLAB_CLANGXX} -std=c++20 -g -O1 -Wall -Wextra -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=undefined -I${CMAKE_SOURCE_DIR} -isystem${urdf_fuzz_eigen}
            ${BULLET_CFLAGS_OTHER} ${urdf_fuzz_bullet} ${URDFDOM_CFLAGS} ${urdf_fuzz_sources} -o ${urdf_fuzz_bin}
            ${BULLET_LDFLAGS} ${URDFDOM_LDFLAGS} ${urdf_fuzz_extra_LDFLAGS}
    DEPENDS ${urdf_fuzz_sources} ${CMAKE_SOURCE_DIR}/sim/physics/urdf_model.hpp
            ${CMAKE_SOURCE_DIR}/sim/physics/urdf_multibody.hpp
            ${CMAKE_SOURCE_DIR}/sim/physics/world.hpp ${CMAKE_SOURCE_DIR}/sim/core/format.hpp
            ${CMAKE_SOURCE_DIR}/sim/physics/mesh.hpp
    COMMENT "Building the URDF loader fuzz target with clang++ (libFuzzer)")
  add_custom_target(urdf_fuzz ALL DEPENDS ${urdf_fuzz_bin})
  # Runs on a scratch copy so the committed corpus is only ever the seeds.
  add_test(NAME urdf_fuzz_loader
    COMMAND sh -c "rm -rf urdf_fuzz_work && mkdir -p urdf_fuzz_work && cp ${CMAKE_CURRENT_SOURCE_DIR}/urdf_fuzz_corpus/* ${CMAKE_SOURCE_DIR}/robots/*/*.urdf urdf_fuzz_work/ && ${urdf_fuzz_bin} -runs=20000 -seed=1 -max_len=8192 -timeout=10 -dict=${CMAKE_CURRENT_SOURCE_DIR}/urdf.dict urdf_fuzz_work"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(urdf_fuzz_loader PROPERTIES LABELS physics TIMEOUT 300)
else()
  message(STATUS "clang++ not found: the URDF loader fuzz target and its ctest are skipped")
endif()
