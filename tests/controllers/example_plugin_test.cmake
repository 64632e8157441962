# ctest ctl_example_plugin: install the `controllers` component into a scratch prefix, build
# examples/controller-plugin against it with find_package(tracklab), then load the example (by
# path, and by name through TRACKLAB_PLUGIN_PATH) and an installed built-in through the host loader.
# Inputs: BUILD_DIR SOURCE_DIR WORK_DIR HOST GENERATOR CMAKE_C_COMPILER CMAKE_CXX_COMPILER.
function(step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
step(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix} --component controllers)
foreach(f include/tracklab/controller.h)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install lacks ${f}")
  endif()
endforeach()
file(GLOB_RECURSE installed_plugins ${prefix}/*/libtracklab_lacr.so)
if(NOT installed_plugins)
  message(FATAL_ERROR "install lacks libtracklab_lacr.so")
endif()

step(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/controller-plugin -B ${WORK_DIR}/build
  -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${prefix}
  -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER} -DCMAKE_C_FLAGS=-Wall\ -Wextra\ -Werror)
step(${CMAKE_COMMAND} --build ${WORK_DIR}/build)

# Hand calculation (example_host's step: robot at (0, -0.1) heading 0, reference along +x at
# 0.3 m/s): v_ref = 0.3, theta_ref = 0, w_ref = 0; e_x = 0, e_y = 0.1, e_theta = 0;
# v = 0.3 cos 0 + 1 * 0 = 0.3; w = 0 + 0.3 (4 * 0.1 + 4 * sin 0) = 0.12.
step(${HOST} ${WORK_DIR}/build/libtracklab_kanayama.so 0.3 0.12)
message(STATUS "${out}")
step(${CMAKE_COMMAND} -E env TRACKLAB_PLUGIN_PATH=${WORK_DIR}/build ${HOST} kanayama 0.3 0.12)
message(STATUS "${out}")

# A built-in from the install, not the build tree: TRACKLAB_PLUGIN_PATH comes first.
list(GET installed_plugins 0 lacr)
get_filename_component(plugin_dir ${lacr} DIRECTORY)
step(${CMAKE_COMMAND} -E env TRACKLAB_PLUGIN_PATH=${plugin_dir} ${HOST} lacr)
string(FIND "${out}" "${plugin_dir}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "lacr was not loaded from the install: ${out}")
endif()
message(STATUS "${out}")
