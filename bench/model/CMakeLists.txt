# The FOPDT model plant against the Bullet robot on the same lacr square run, in the same run.
add_executable(bench_model model_bench.cpp)
target_link_libraries(bench_model PRIVATE tracklab_experiment tracklab_physics benchmark::benchmark)
add_dependencies(bench_model tracklab_controllers)
