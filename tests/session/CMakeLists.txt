# The session layer in-process: runs on the Bullet robot through the run loop.
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_closed_loop_test)
add_dependencies(session_closed_loop_test tracklab_controllers)
# The sweep's parts that need no robot: specs, statistics, the runs table.
tracklab_add_gtests(LIBS tracklab_session
  TESTS session_sweep_spec_test session_statistics_test session_runs_table_test)
# The sweep engine on the Bullet robot (threads, resume, failing runs from the faulty plugin).
tracklab_add_gtests(LIBS tracklab_session TESTS session_sweep_test)
add_dependencies(session_sweep_test tracklab_controllers)
if(TARGET ctl_plugin_faulty)
  add_dependencies(session_sweep_test ctl_plugin_faulty)
endif()
# make_backend with robot variation: the Bullet robot gets it, arcos refuses it.
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_robot_variation_test)
# The tuner: its parser and search over a stand-in runner, then short runs on the Bullet robot.
tracklab_add_gtests(LIBS tracklab_session TESTS session_tune_test)
add_dependencies(session_tune_test tracklab_controllers)
# The report page: escaping, relative links, the comparison's table beside the paper's.
tracklab_add_gtests(LIBS tracklab_session TESTS session_report_test)
# --backend model through make_backend, the scenario's model.* keys and a run's determinism.
tracklab_add_gtests(LIBS tracklab_session TESTS session_model_backend_test)
add_dependencies(session_model_backend_test tracklab_controllers)
# Issue 14: obstacles in a scenario's world, a run into a wall (contact column, collisions).
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_obstacles_test)
add_dependencies(session_obstacles_test tracklab_controllers)
# Issue 12: the second robot (robots/burger) in closed loop and identified.
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_burger_test)
add_dependencies(session_burger_test tracklab_controllers)
