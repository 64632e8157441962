# The `tracklab` command run as a user runs it.
# The ARCOS round trip runs against a server paced by the wall clock: alone, so load from a
# parallel test does not stretch its command latency.
set(TRACKLAB_SERIAL_TESTS cli_arcos_test)
set(cli_tests cli_arcos_test cli_commands_test)
tracklab_add_gtests(TESTS ${cli_tests})
foreach(name ${cli_tests})
  add_dependencies(${name} tracklab tracklab_controllers)
  if(TARGET ctl_plugin_faulty)  # a plugin that fails on request, from tests/controllers
    add_dependencies(${name} ctl_plugin_faulty)
  endif()
  target_compile_definitions(${name} PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")
endforeach()
