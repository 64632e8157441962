# A whole 60-s square run with a controller, logging and metrics, against the same 60 simulated
# seconds of physics alone, in the same run.
add_executable(bench_run_loop run_loop_bench.cpp)
target_link_libraries(bench_run_loop PRIVATE tracklab_experiment tracklab_physics benchmark::benchmark)
add_dependencies(bench_run_loop tracklab_controllers)
