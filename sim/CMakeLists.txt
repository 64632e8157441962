# The simulation's layers, each one library linking only what it uses:
#   core <- robot <- physics;  robot <- experiment;  core <- hardware;
#   experiment + hardware (+ physics, render privately) <- session <- batch (sweeps, tuning, MPI);
#   experiment + hardware (+ physics, render privately) <- serve (the served world);
#   session (+ batch, serve, physics, render privately) <- calibrate (sim-to-real fits);
#   session, batch, serve, calibrate <- cli (the `tracklab` command) and python/.
foreach(layer core robot physics experiment hardware session batch serve calibrate cli)
  add_subdirectory(${layer})
endforeach()
