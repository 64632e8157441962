# compute() per call of each built-in through the host loader, as a ratio to an empty plugin's
# compute() through the same ABI and loader in the same run.
add_library(ctl_bench_empty MODULE empty_plugin.c)
target_link_libraries(ctl_bench_empty PRIVATE tracklab::abi)
set_target_properties(ctl_bench_empty PROPERTIES PREFIX "lib" OUTPUT_NAME tracklab_bench_empty
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# The loader's source on its own, so the benchmark does not wait on the rest of tracklab_sim.
add_executable(bench_controllers controllers_bench.cpp ${CMAKE_SOURCE_DIR}/sim/controller_plugin.cpp)
target_include_directories(bench_controllers PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(bench_controllers PRIVATE tracklab::abi benchmark::benchmark ${CMAKE_DL_LIBS})
target_compile_definitions(bench_controllers PRIVATE
  CTL_BENCH_EMPTY_PLUGIN="$<TARGET_FILE:ctl_bench_empty>")
add_dependencies(bench_controllers ctl_bench_empty tracklab_controllers)
