# Runs prepared from scenarios and carried out, comparisons, recording and served worlds; the one
# layer that picks backends by name, so it links physics and hardware privately.
add_library(tracklab_session STATIC
  run_session.cpp backends.cpp comparison.cpp recording.cpp served_world.cpp
  sweep_spec.cpp statistics.cpp runs_table.cpp)
target_link_libraries(tracklab_session
  PUBLIC tracklab_experiment tracklab_hardware
  PRIVATE tracklab_physics tracklab_render yaml-cpp Threads::Threads)
