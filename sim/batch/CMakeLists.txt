# Many runs: sweep specs, benchmark suites, the sweep engine and its runs table, statistics, tuning, MPI ranks.
add_library(tracklab_batch STATIC sweep_spec.cpp statistics.cpp runs_table.cpp sweep.cpp
  point_process.cpp tune.cpp bench.cpp)
# NLopt (Debian's libnlopt-cxx-dev) for `tracklab tune`.
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET GLOBAL nlopt_cxx)
target_link_libraries(tracklab_batch
  PUBLIC tracklab_session
  PRIVATE tracklab_render yaml-cpp Threads::Threads PkgConfig::NLOPT)
# Sweeps over MPI ranks, only when MPI was found; the command links it and compiles its use in.
if(MPI_CXX_FOUND)
  add_library(tracklab_mpi STATIC mpi_runner.cpp)
  target_link_libraries(tracklab_mpi PUBLIC tracklab_batch PRIVATE MPI::MPI_CXX Threads::Threads)
  target_compile_definitions(tracklab_mpi PUBLIC TRACKLAB_WITH_MPI)
endif()
