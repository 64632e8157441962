# The version outputs record (run.yaml, index.html): `git describe` of the tree at configure
# time, the project version alone without git.
set(TRACKLAB_VERSION_STRING ${PROJECT_VERSION})
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${CMAKE_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --tags --always --dirty
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE _tracklab_describe
                  RESULT_VARIABLE _tracklab_git_rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_tracklab_git_rc EQUAL 0 AND _tracklab_describe)
    set(TRACKLAB_VERSION_STRING "${PROJECT_VERSION} (git ${_tracklab_describe})")
  endif()
endif()
configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
# Runs prepared from scenarios and carried out, comparisons, recording and served worlds; the one
# layer that picks backends by name, so it links physics and hardware privately.
add_library(tracklab_session STATIC
  run_session.cpp backends.cpp comparison.cpp recording.cpp served_world.cpp
  sweep_spec.cpp statistics.cpp runs_table.cpp sweep.cpp params_file.cpp tune.cpp report.cpp
  run_notes.cpp   ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
# NLopt (Debian's libnlopt-cxx-dev) for `tracklab tune`.
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET GLOBAL nlopt_cxx)
target_link_libraries(tracklab_session
  PUBLIC tracklab_experiment tracklab_hardware
  PRIVATE tracklab_physics tracklab_render yaml-cpp Threads::Threads PkgConfig::NLOPT)
# Sweeps over MPI ranks, only when MPI was found; the command links it and compiles its use in.
if(MPI_CXX_FOUND)
  add_library(tracklab_mpi STATIC mpi_runner.cpp)
  target_link_libraries(tracklab_mpi PUBLIC tracklab_session PRIVATE MPI::MPI_CXX Threads::Threads)
  target_compile_definitions(tracklab_mpi PUBLIC TRACKLAB_WITH_MPI)
endif()
