# The Python module: tracklab/_core (pybind11 over the session layer) and the package around it.
# In the build tree the package is ${CMAKE_BINARY_DIR}/python/tracklab, so
#   PYTHONPATH=build/python /usr/bin/python3 -c "import tracklab"
# works; `cmake --install build --component python` puts it under <prefix>/${TRACKLAB_PYTHON_INSTALL_DIR}.
set(py_package_dir ${CMAKE_BINARY_DIR}/python/tracklab)
set(py_sources __init__.py _sweep.py _env.py)

# pybind11 compiles a Release or MinSizeRel module with -flto unless this is defined; GCC's LTO
# objects hold no machine code, so lld (the top CMakeLists' linker where installed) would write a
# module without PyInit__core. The libraries it links are not LTO objects either, so the module
# loses nothing; CMAKE_INTERPROCEDURAL_OPTIMIZATION=ON still turns it on (with ld.bfd).
if(NOT DEFINED CMAKE_INTERPROCEDURAL_OPTIMIZATION)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
endif()
pybind11_add_module(tracklab_python MODULE bindings.cpp python_controller.cpp sweep_bindings.cpp
                    env_bindings.cpp)
target_include_directories(tracklab_python PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(tracklab_python PRIVATE tracklab_batch tracklab_serve tracklab_physics)
set_target_properties(tracklab_python PROPERTIES
  OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${py_package_dir})
# The built-in plugins are loaded at run time by name, like the command's.
add_dependencies(tracklab_python tracklab_controllers)

# The pure-Python files, linked (edits show without a rebuild), and where the data is.
file(MAKE_DIRECTORY ${py_package_dir})
foreach(f ${py_sources})
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/tracklab/${f} ${py_package_dir}/${f} SYMBOLIC)
endforeach()
# In the build tree: absolute folders of this build.
set(TRACKLAB_PY_DATA_DIR "${CMAKE_BINARY_DIR}/share/tracklab")
set(TRACKLAB_PY_PLUGIN_DIR "${TRACKLAB_BUILD_PLUGIN_DIR}")
set(TRACKLAB_PY_EXE "${CMAKE_BINARY_DIR}/tracklab")
set(TRACKLAB_PY_RELATIVE False)
configure_file(tracklab/_paths.py.in ${py_package_dir}/_paths.py @ONLY)

# Installed: relative to the package, so the prefix may move. /usr/bin/python3 on Debian reads
# <prefix>/lib/python3/dist-packages for /usr and lib/python3.X/dist-packages for /usr/local.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_py_default lib/python3/dist-packages)
else()
  set(_py_default lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(TRACKLAB_PYTHON_INSTALL_DIR ${_py_default} CACHE STRING
    "Where `cmake --install --component python` puts the tracklab package, under the prefix")
file(RELATIVE_PATH TRACKLAB_PY_DATA_DIR /_/${TRACKLAB_PYTHON_INSTALL_DIR}/tracklab
     /_/${CMAKE_INSTALL_DATADIR}/tracklab)
file(RELATIVE_PATH TRACKLAB_PY_PLUGIN_DIR /_/${TRACKLAB_PYTHON_INSTALL_DIR}/tracklab
     /_/${TRACKLAB_INSTALL_PLUGIN_DIR})
file(RELATIVE_PATH TRACKLAB_PY_EXE /_/${TRACKLAB_PYTHON_INSTALL_DIR}/tracklab
     /_/${CMAKE_INSTALL_BINDIR}/tracklab)
set(TRACKLAB_PY_RELATIVE True)
configure_file(tracklab/_paths.py.in ${CMAKE_CURRENT_BINARY_DIR}/install/_paths.py @ONLY)

# What the host needs to run "python:package.module:Class" controllers in a process without
# Python (the command, a sweep's workers): libpython's soname and where the package is.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
                "import sysconfig; print(sysconfig.get_config_var('INSTSONAME'))"
                OUTPUT_VARIABLE _py_soname OUTPUT_STRIP_TRAILING_WHITESPACE)
file(RELATIVE_PATH _py_from_bin /_/${CMAKE_INSTALL_BINDIR} /_/${TRACKLAB_PYTHON_INSTALL_DIR})
set_source_files_properties(${CMAKE_SOURCE_DIR}/sim/experiment/python_host.cpp
  TARGET_DIRECTORY tracklab_experiment PROPERTIES COMPILE_DEFINITIONS
  "TRACKLAB_LIBPYTHON=\"${_py_soname}\";TRACKLAB_BUILD_PYTHON_DIR=\"${CMAKE_BINARY_DIR}/python\";TRACKLAB_INSTALL_PYTHON_DIR=\"${_py_from_bin}\"")

set(_py_dest ${TRACKLAB_PYTHON_INSTALL_DIR}/tracklab)
install(TARGETS tracklab_python LIBRARY DESTINATION ${_py_dest} COMPONENT python)
list(TRANSFORM py_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/tracklab/ OUTPUT_VARIABLE _py_files)
install(FILES ${_py_files} ${CMAKE_CURRENT_BINARY_DIR}/install/_paths.py
        DESTINATION ${_py_dest} COMPONENT python)

if(TRACKLAB_BUILD_TESTS)
  # The pytest suite, one ctest per file, on the build tree's package and command.
  set(py_env
    PYTHONPATH=${CMAKE_BINARY_DIR}/python
    TRACKLAB_EXE=$<TARGET_FILE:tracklab>
    TRACKLAB_SOURCE_DIR=${CMAKE_SOURCE_DIR}
    TRACKLAB_FAULTY_PLUGIN=$<TARGET_FILE:ctl_plugin_faulty>
    MPLBACKEND=Agg
    PYTHONDONTWRITEBYTECODE=1)
  foreach(t run controller errors interrupt compare identify serve sweep python_sweep env install)
    add_test(NAME python_${t}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${t}.py)
    set_tests_properties(python_${t} PROPERTIES LABELS python TIMEOUT 300
                         ENVIRONMENT "${py_env}")
  endforeach()
  # A Release build of the module beside this one, compiled with this build type's flags so that
  # ccache serves its objects: what is tested is the build type's link, not the optimiser.
  string(TOUPPER "${CMAKE_BUILD_TYPE}" _py_config)
  add_test(NAME python_release_module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_release_module.py)
  set_tests_properties(python_release_module PROPERTIES LABELS python TIMEOUT 900 ENVIRONMENT
    "${py_env};TRACKLAB_BINARY_DIR=${CMAKE_BINARY_DIR};TRACKLAB_CONFIG_CXX_FLAGS=${CMAKE_CXX_FLAGS_${_py_config}};TRACKLAB_CXX_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}")
  # Serving paces the world by the wall clock: not beside another test.
  set_tests_properties(python_serve PROPERTIES RUN_SERIAL TRUE)
  set_tests_properties(python_install PROPERTIES ENVIRONMENT
                       "${py_env};TRACKLAB_BINARY_DIR=${CMAKE_BINARY_DIR};TRACKLAB_PYTHON_INSTALL_DIR=${TRACKLAB_PYTHON_INSTALL_DIR}")
  add_test(NAME python_example_pure_pursuit
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/examples/python/pure_pursuit.py
                   --out ${CMAKE_CURRENT_BINARY_DIR}/example-pp --duration 8)
  set_tests_properties(python_example_pure_pursuit PROPERTIES LABELS python TIMEOUT 300
                       ENVIRONMENT "${py_env}")
endif()
