# The sweep's parts that need no robot: specs, statistics, the runs table.
tracklab_add_gtests(LIBS tracklab_batch
  TESTS batch_sweep_spec_test batch_statistics_test batch_runs_table_test)
# The sweep engine on the Bullet robot (threads, resume, failing runs from the faulty plugin).
tracklab_add_gtests(LIBS tracklab_batch TESTS batch_sweep_test)
add_dependencies(batch_sweep_test tracklab_controllers)
if(TARGET ctl_plugin_faulty)
  add_dependencies(batch_sweep_test ctl_plugin_faulty)
endif()
# The tuner: its parser and search over a stand-in runner, then short runs on the Bullet robot.
tracklab_add_gtests(LIBS tracklab_batch TESTS batch_tune_test)
add_dependencies(batch_tune_test tracklab_controllers)
# The benchmark: the quick suite on the Bullet robot (ties, a worse and a failing controller).
tracklab_add_gtests(LIBS tracklab_batch TESTS batch_bench_test)
add_dependencies(batch_bench_test tracklab_controllers)
if(TARGET ctl_plugin_faulty)
  add_dependencies(batch_bench_test ctl_plugin_faulty)
endif()
