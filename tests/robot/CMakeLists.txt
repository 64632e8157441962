tracklab_add_gtests(LIBS tracklab_robot
  TESTS robot_firmware_test robot_fopdt_test robot_profile_test robot_profile_override_test
        robot_model_backend_test robot_profile_ranges_test robot_profile_physics_test)
# Reads the shipped profile with yaml-cpp itself, to check the loader's key list against the file.
target_link_libraries(robot_profile_override_test PRIVATE yaml-cpp)
