# The served world: the Bullet robots, sonar, bumpers and obstacles behind `tracklab serve`'s
# ARCOS server (sim/hardware/arcos/served_robot.hpp is the seam between them). The scene shapes
# the recorder draws come from the session layer.
add_library(tracklab_serve STATIC served_world.cpp)
target_link_libraries(tracklab_serve
  PUBLIC tracklab_experiment tracklab_hardware
  PRIVATE tracklab_session tracklab_physics tracklab_render)
