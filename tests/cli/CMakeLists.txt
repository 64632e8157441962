# The `tracklab` command run as a user runs it.
# The ARCOS round trip runs in lockstep (serve --lockstep): deterministic, so it may run beside
# other tests.
set(cli_tests cli_arcos_test cli_commands_test cli_sweep_test cli_tune_test cli_bench_test cli_model_test
              cli_outputs_test cli_claims_test cli_controllers_test)
tracklab_add_gtests(LIBS tracklab_core TESTS ${cli_tests})
foreach(name ${cli_tests})
  add_dependencies(${name} tracklab tracklab_controllers)
  if(TARGET ctl_plugin_faulty)  # a plugin that fails on request, from tests/controllers
    add_dependencies(${name} ctl_plugin_faulty)
  endif()
  target_compile_definitions(${name} PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")
endforeach()

# Recording, calibrating and replaying as a user does; reads the calibrated profile back.
tracklab_add_gtests(LIBS tracklab_robot TESTS cli_calibrate_test)
add_dependencies(cli_calibrate_test tracklab tracklab_controllers)
target_compile_definitions(cli_calibrate_test PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")

# robot init / check on the second robot, and the commands taking it by profile.
tracklab_add_gtests(LIBS tracklab_robot TESTS cli_robot_test)
add_dependencies(cli_robot_test tracklab tracklab_controllers)
target_compile_definitions(cli_robot_test PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")

# The installed program away from the source and build trees.
add_test(NAME cli_install_runs_away_from_the_source_tree
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/install-test)
set_tests_properties(cli_install_runs_away_from_the_source_tree PROPERTIES LABELS cli TIMEOUT 300)
# With MPI built, the sweep test also runs `mpirun -n 3 tracklab sweep` against the threads.
if(TARGET tracklab_mpi AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(cli_sweep_test PRIVATE TRACKLAB_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
# The command's rough edges, run.yaml's provenance and the report page; reads snapshots back
# through render/.
tracklab_add_gtests(LIBS tracklab_render TESTS cli_report_test)
add_dependencies(cli_report_test tracklab tracklab_controllers)
target_compile_definitions(cli_report_test PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")
# The report page in headless Chromium (label `browser`): images load, the race plays, the
# screenshot is a page. It skips, and says so, only when chromium is not installed.
add_executable(cli_report_browser_test cli_report_browser_test.cpp)
target_link_libraries(cli_report_browser_test PRIVATE tracklab_render tracklab_test_support
                                                      GTest::gtest GTest::gtest_main)
target_compile_definitions(cli_report_browser_test PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>"
                           TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(cli_report_browser_test tracklab tracklab_controllers)
add_test(NAME cli_report_in_browser COMMAND cli_report_browser_test)
set_tests_properties(cli_report_in_browser PROPERTIES LABELS "cli;browser" TIMEOUT 300
                     SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
# Signals and controller errors end `run --backend arcos` with the stop reaching the robot: an
# ARCOS server (tracklab_hardware) in the test process watches what arrives.
tracklab_add_gtests(LIBS tracklab_hardware TESTS cli_safety_test)
add_dependencies(cli_safety_test tracklab tracklab_controllers ctl_plugin_faulty)
target_compile_definitions(cli_safety_test PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")
# Inputs that must not hang or crash the command: YAML that expands without end, controllers that
# never return (an ARCOS server in the test process sees the stop arrive).
tracklab_add_gtests(LIBS tracklab_hardware TESTS cli_reliability_test)
add_dependencies(cli_reliability_test tracklab tracklab_controllers ctl_plugin_faulty
                 ctl_plugin_sleepy)
target_compile_definitions(cli_reliability_test PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")

# excite on the served RampRobot over the ARCOS wire: the caps, the soft start, the fence.
tracklab_add_gtests(LIBS tracklab_session TESTS cli_excite_safety_test)
add_dependencies(cli_excite_safety_test tracklab)
target_compile_definitions(cli_excite_safety_test PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")
