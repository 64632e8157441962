# `tracklab calibrate`'s fit of the default plan's 3 minutes on the default ~10 parameters,
# against the cost of one Bullet replay of the same log, in the same run.
add_executable(bench_calibrate calibrate_bench.cpp)
target_link_libraries(bench_calibrate PRIVATE tracklab_calibrate tracklab_physics benchmark::benchmark)
target_compile_definitions(bench_calibrate PRIVATE TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
