# Runs prepared from scenarios and carried out, comparisons, recording and served worlds; the one
# layer that picks backends by name, so it links physics and hardware privately.
add_library(tracklab_session STATIC
  run_session.cpp backends.cpp comparison.cpp recording.cpp served_world.cpp
  sweep_spec.cpp statistics.cpp runs_table.cpp sweep.cpp params_file.cpp tune.cpp)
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
