# Controller tests: the plugin host (tracklab_experiment) loading the built-ins from the build's
# plugin folder exactly as the command does.

# Small plugins that misbehave, one per loader error; kept out of the build's plugin folder so
# `tracklab controllers` never lists them.
set(CTL_TEST_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/plugins)
set(ctl_test_plugins)
function(ctl_test_plugin name source)
  add_library(ctl_plugin_${name} MODULE ${source})
  target_link_libraries(ctl_plugin_${name} PRIVATE tracklab::abi)
  target_compile_definitions(ctl_plugin_${name} PRIVATE PLUGIN_NAME="${name}" ${ARGN})
  set_target_properties(ctl_plugin_${name} PROPERTIES PREFIX "lib" OUTPUT_NAME tracklab_${name}
    LIBRARY_OUTPUT_DIRECTORY ${CTL_TEST_PLUGIN_DIR})
  set(ctl_test_plugins ${ctl_test_plugins} ctl_plugin_${name} PARENT_SCOPE)
endfunction()
ctl_test_plugin(faulty plugins/faulty.cpp)
ctl_test_plugin(sleepy plugins/sleepy.cpp)
ctl_test_plugin(empty plugins/variants.c VARIANT_EMPTY)
ctl_test_plugin(misnamed plugins/variants.c VARIANT_MISNAMED)
ctl_test_plugin(bad_abi plugins/variants.c VARIANT_BAD_ABI)
ctl_test_plugin(no_entry plugins/variants.c VARIANT_NO_ENTRY)
ctl_test_plugin(bad_default plugins/variants.c VARIANT_BAD_DEFAULT)
ctl_test_plugin(no_compute plugins/variants.c VARIANT_NO_COMPUTE)
ctl_test_plugin(entry_null plugins/variants.c VARIANT_ENTRY_NULL)
ctl_test_plugin(entry_throws plugins/faulty.cpp ENTRY_THROWS)
ctl_test_plugin(entry_throws_other plugins/faulty.cpp ENTRY_THROWS_OTHER)
# A plugin of the previous ABI version, built from a copy of its header (abi_v2/), which comes
# before the tree's own on its include path.
ctl_test_plugin(abi_v2 plugins/abi_v2.c)
target_include_directories(ctl_plugin_abi_v2 BEFORE PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/abi_v2)
# Not a shared library at all: dlopen must fail with a message, not crash.
file(WRITE ${CTL_TEST_PLUGIN_DIR}/libtracklab_not_elf.so "this is not an ELF file\n")

set(ctl_tests ctl_builtin_test ctl_closed_loop_test ctl_loader_test
  ctl_concurrent_test ctl_lacr_options_test ctl_host_checks_test)
tracklab_add_gtests(LIBS tracklab_experiment TESTS ${ctl_tests})
foreach(name ${ctl_tests})
  add_dependencies(${name} tracklab_controllers ${ctl_test_plugins})
  target_compile_definitions(${name} PRIVATE CTL_TEST_PLUGIN_DIR="${CTL_TEST_PLUGIN_DIR}")
endforeach()

# The out-of-tree example: install the `controllers` component into a scratch prefix, build
# examples/controller-plugin against it with find_package(tracklab), load the result through the
# host loader and compute one step (ctl_example_host checks the numbers).
add_executable(ctl_example_host example_host.cpp)
target_link_libraries(ctl_example_host PRIVATE tracklab_experiment)
add_dependencies(ctl_example_host tracklab_controllers)
add_test(NAME ctl_example_plugin
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/example-plugin -DHOST=$<TARGET_FILE:ctl_example_host>
    -DGENERATOR=${CMAKE_GENERATOR} -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/example_plugin_test.cmake)
set_tests_properties(ctl_example_plugin PROPERTIES LABELS controllers TIMEOUT 300)
