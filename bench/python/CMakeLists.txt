# The Python controller's per-period overhead: `cmake --build build --target bench_python` runs
# bench_python_controller.py against the empty C plugin of bench/controllers, in the same run.
add_custom_target(bench_python
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
          ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench_python_controller.py
          --empty $<TARGET_FILE:ctl_bench_empty>
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  DEPENDS tracklab_python ctl_bench_empty
  USES_TERMINAL)

# tracklab.VectorEnv with 16 robots against 16 single Env runs: `--target bench_vector_env`.
add_custom_target(bench_vector_env
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
          ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench_vector_env.py --robots 16
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  DEPENDS tracklab_python tracklab
  USES_TERMINAL)
# 40 runs of a trivial Python controller against the pi plugin, and --jobs 2 over --jobs 1:
# `--target bench_python_sweep`.
add_custom_target(bench_python_sweep
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}
          ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench_python_sweep.py --runs 40
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  DEPENDS tracklab_python tracklab tracklab_controllers
  USES_TERMINAL)
