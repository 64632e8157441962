# One simulated second of a served Pioneer in the ARIA office map, 16 sonars firing as ARCOS
# fires them, as a ratio to the same run with the sonar off (SONAR 0), in the same run.
add_executable(bench_sonar sonar_bench.cpp)
target_link_libraries(bench_sonar PRIVATE tracklab_session tracklab_serve benchmark::benchmark)
target_compile_definitions(bench_sonar PRIVATE TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
