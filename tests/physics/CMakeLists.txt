tracklab_add_gtests(LIBS tracklab_physics
  TESTS physics_drive_test physics_identify_test physics_motor_test physics_urdf_test
        physics_variation_test)
# physics_identify_test runs the identification experiment on the Bullet robot.
target_link_libraries(physics_identify_test PRIVATE tracklab_experiment)
