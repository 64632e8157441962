# End-to-end tests: the run loop on the Bullet robot in-process, and the `tracklab` command run
# as a user runs it.
# The ARCOS round trip runs against a server paced by the wall clock: alone, so load from a
# parallel test does not stretch its command latency.
set(TRACKLAB_SERIAL_TESTS app_arcos_test)
tracklab_add_gtests(tracklab_sim)
file(GLOB app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${app_tests})
  get_filename_component(name ${src} NAME_WE)
  add_dependencies(${name} tracklab tracklab_controllers)
  if(TARGET ctl_plugin_faulty)  # a plugin that fails on request, from tests/controllers
    add_dependencies(${name} ctl_plugin_faulty)
  endif()
  target_compile_definitions(${name} PRIVATE TRACKLAB_EXE="$<TARGET_FILE:tracklab>")
endforeach()
