# The robot as models, no physics engine: profile, DC motor, firmware, FOPDT, the FOPDT plant.
add_library(tracklab_robot STATIC profile.cpp motor.cpp firmware.cpp fopdt.cpp model_backend.cpp)
target_link_libraries(tracklab_robot PUBLIC tracklab_core PRIVATE yaml-cpp Eigen3::Eigen)
