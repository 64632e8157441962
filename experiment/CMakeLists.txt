# Scenario, trajectories, metrics, the tracking run, identification and the plugin host: what an
# experiment is, on any backend.
add_library(tracklab_experiment STATIC
  scenario.cpp trajectory.cpp metrics.cpp tracking_run.cpp identify.cpp controller_plugin.cpp)
target_link_libraries(tracklab_experiment
  PUBLIC tracklab_robot tracklab::abi Eigen3::Eigen
  PRIVATE yaml-cpp ${CMAKE_DL_LIBS})
