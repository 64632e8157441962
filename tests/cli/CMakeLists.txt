# The `tracklab` command run as a user runs it.
# The ARCOS round trip runs against a server paced by the wall clock: alone, so load from a
# parallel test does not stretch its command latency.
set(TRACKLAB_SERIAL_TESTS cli_arcos_test)
set(cli_tests cli_arcos_test cli_commands_test cli_sweep_test cli_tune_test)
tracklab_add_gtests(TESTS ${cli_tests})
foreach(name ${cli_tests})
  add_dependencies(${name} tracklab tracklab_controllers)
  if(TARGET ctl_plugin_faulty)  # a plugin that fails on request, from tests/controllers
    add_dependencies(${name} ctl_plugin_faulty)
  endif()
  target_compile_definitions(${name} PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")
endforeach()

# The installed program away from the source and build trees.
add_test(NAME cli_install_runs_away_from_the_source_tree
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/install-test)
set_tests_properties(cli_install_runs_away_from_the_source_tree PROPERTIES LABELS cli TIMEOUT 300)
# With MPI built, the sweep test also runs `mpirun -n 3 tracklab sweep` against the threads.
if(TARGET tracklab_mpi AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(cli_sweep_test PRIVATE TRACKLAB_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
