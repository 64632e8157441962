tracklab_add_gtests(LIBS tracklab_experiment
  TESTS experiment_fopdt_identify_test experiment_metrics_test
        experiment_safety_test experiment_scenario_atomic_file_test experiment_scenario_test experiment_traj_csv_test
        experiment_traj_shapes_test experiment_robot_variation_test)
# The run loop's stops, on a spy backend, with the misbehaving test plugin of tests/controllers
# (defined later; a target dependency is resolved when the build is generated).
tracklab_add_gtests(LIBS tracklab_experiment TESTS experiment_tracking_run_test)
add_dependencies(experiment_tracking_run_test ctl_plugin_faulty ctl_plugin_sleepy)
