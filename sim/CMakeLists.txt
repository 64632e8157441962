# The simulation's layers, each one library linking only what it uses:
#   core <- robot <- physics;  robot <- experiment;  core <- hardware;
#   experiment + hardware (+ physics, render privately) <- session <- batch (sweeps, tuning, MPI);
#   experiment + hardware (+ physics, render privately) <- serve (the served world);
#   session, batch, serve <- cli (the `tracklab` command) and python/.
foreach(layer core robot physics experiment hardware session batch serve cli)
  add_subdirectory(${layer})
endforeach()
