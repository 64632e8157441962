# compute() per call of each built-in through the host loader, as a ratio to an empty plugin's
# compute() through the same ABI and loader in the same run.
add_library(ctl_bench_empty MODULE empty_plugin.c)
target_link_libraries(ctl_bench_empty PRIVATE tracklab::abi)
set_target_properties(ctl_bench_empty PROPERTIES PREFIX "lib" OUTPUT_NAME tracklab_bench_empty
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

add_executable(bench_controllers controllers_bench.cpp)
target_link_libraries(bench_controllers PRIVATE tracklab_experiment benchmark::benchmark)
target_compile_definitions(bench_controllers PRIVATE
  CTL_BENCH_EMPTY_PLUGIN="$<TARGET_FILE:ctl_bench_empty>")
add_dependencies(bench_controllers ctl_bench_empty tracklab_controllers)
