# ARCOS server costs per report, per command and per simulated robot-second, as ratios to a
# memcpy of the same bytes measured in the same run.
add_executable(bench_arcos arcos_bench.cpp)
target_compile_definitions(bench_arcos PRIVATE TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(bench_arcos PRIVATE tracklab_session tracklab_serve benchmark::benchmark)
