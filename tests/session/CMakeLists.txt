# The session layer in-process: runs on the Bullet robot through the run loop.
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_closed_loop_test)
add_dependencies(session_closed_loop_test tracklab_controllers)
# make_backend with robot variation: the Bullet robot gets it, arcos refuses it.
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_robot_variation_test)
# The report page: escaping, relative links, the comparison's table beside the paper's.
tracklab_add_gtests(LIBS tracklab_session TESTS session_report_test)
# --backend model through make_backend, the scenario's model.* keys and a run's determinism.
tracklab_add_gtests(LIBS tracklab_session TESTS session_model_backend_test)
add_dependencies(session_model_backend_test tracklab_controllers)
# Obstacles in a scenario's world, a run into a wall (contact column, collisions).
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_obstacles_test)
add_dependencies(session_obstacles_test tracklab_controllers)
# The second robot (robots/burger) in closed loop and identified.
tracklab_add_gtests(LIBS tracklab_session tracklab_physics TESTS session_burger_test)
add_dependencies(session_burger_test tracklab_controllers)
