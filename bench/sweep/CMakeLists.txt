# The sweep on threads against one thread and against a plain loop of TrackingRun, and (a
# script, as it needs mpirun) MPI ranks against threads; ratios of wall times in the same run.
add_executable(bench_sweep sweep_bench.cpp)
target_link_libraries(bench_sweep PRIVATE tracklab_batch benchmark::benchmark)
target_include_directories(bench_sweep PRIVATE ${CMAKE_SOURCE_DIR})
add_dependencies(bench_sweep tracklab_controllers)
