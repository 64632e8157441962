# The session layer in-process: runs on the Bullet robot through the run loop.
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_closed_loop_test)
add_dependencies(session_closed_loop_test tracklab_controllers)
# The sweep's parts that need no robot: specs, statistics, the runs table.
tracklab_add_gtests(LIBS tracklab_session
  TESTS session_sweep_spec_test session_statistics_test session_runs_table_test)
