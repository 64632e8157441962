tracklab_add_gtests(LIBS tracklab_experiment
  TESTS experiment_fopdt_identify_test experiment_metrics_test
        experiment_scenario_atomic_file_test experiment_scenario_test experiment_traj_csv_test
        experiment_traj_shapes_test experiment_robot_variation_test)
