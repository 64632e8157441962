# OpenSSL's libcrypto (Debian's libssl-dev): the SHA-256 of each plugin a run loads.
pkg_check_modules(LIBCRYPTO REQUIRED IMPORTED_TARGET GLOBAL libcrypto)
# Scenario, trajectories, metrics, the tracking run, identification and the plugin host: what an
# experiment is, on any backend.
add_library(tracklab_experiment STATIC
  scenario.cpp trajectory.cpp metrics.cpp safety.cpp tracking_run.cpp identify.cpp controller_plugin.cpp
  python_host.cpp)
target_link_libraries(tracklab_experiment
  PUBLIC tracklab_robot tracklab::abi Eigen3::Eigen
  PRIVATE yaml-cpp PkgConfig::LIBCRYPTO ${CMAKE_DL_LIBS})
