# One simulated second of the Pioneer (the profile's physics + motors + firmware, through SimBackend,
# and the same at the 1 kHz reference settings) as a ratio to a bare Bullet loop stepping the same
# multibody in the same run.
add_executable(bench_sim_step sim_step_bench.cpp)
target_link_libraries(bench_sim_step PRIVATE tracklab_physics benchmark::benchmark)
target_compile_definitions(bench_sim_step PRIVATE TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
