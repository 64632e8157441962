# The Python controller's per-period overhead: `cmake --build build --target bench_python` runs
# bench_python_controller.py against the empty C plugin of bench/controllers, in the same run.
add_custom_target(bench_python
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python
          ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/bench_python_controller.py
          --empty $<TARGET_FILE:ctl_bench_empty>
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  DEPENDS tracklab_python ctl_bench_empty
  USES_TERMINAL)
