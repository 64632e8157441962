# Sim-to-real calibration: excitation plans, the recorder, replays of a recorded command stream
# on the simulated robot, the sim-to-real gap and the fit of the profile to a robot's logs.
add_library(tracklab_calibrate STATIC plan.cpp log.cpp excite.cpp replay.cpp fit.cpp outputs.cpp)
target_link_libraries(tracklab_calibrate
  PUBLIC tracklab_session Eigen3::Eigen
  PRIVATE tracklab_batch tracklab_serve tracklab_physics tracklab_render yaml-cpp PkgConfig::NLOPT)
