# Sim-to-real calibration: plans, logs and their checks, replays, and fits against a served robot
# (`serve --lockstep` in-process, its profile perturbed) recorded through the ARCOS client.
tracklab_add_gtests(LIBS tracklab_calibrate TESTS calibrate_plan_test)
tracklab_add_gtests(LIBS tracklab_calibrate tracklab_serve TESTS calibrate_log_test calibrate_fit_test)
tracklab_add_gtests(LIBS tracklab_calibrate tracklab_serve tracklab_physics TESTS calibrate_truth_test)
