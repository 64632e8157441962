# The simulation's layers, each one library linking only what it uses:
#   core <- robot <- physics;  robot <- experiment;  core <- hardware;
#   experiment + hardware (+ physics, render privately) <- session <- cli (the `tracklab`
#   command) and python/.
foreach(layer core robot physics experiment hardware session cli)
  add_subdirectory(${layer})
endforeach()
