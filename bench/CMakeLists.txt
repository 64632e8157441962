# Benchmarks: each reports its cost as a ratio to a baseline measured in the same run.
find_package(benchmark REQUIRED)
foreach(d arcos calibrate controllers model physics render run_loop sim_step sweep sonar)
  add_subdirectory(${d})
endforeach()
if(TRACKLAB_BUILD_PYTHON)
  add_subdirectory(python)
endif()
