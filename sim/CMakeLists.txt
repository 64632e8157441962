# The simulator and everything robot-side that is not hardware: world, URDF loading, motors,
# firmware, the backend interface, identification, trajectories, metrics, the run loop.
file(GLOB TRACKLAB_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(tracklab_sim STATIC ${TRACKLAB_SIM_SOURCES})
target_include_directories(tracklab_sim PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tracklab_sim
  PUBLIC tracklab::abi Eigen3::Eigen yaml-cpp PkgConfig::BULLET PkgConfig::URDFDOM ${CMAKE_DL_LIBS}
         Threads::Threads)
# Scenarios built without a file find robots/ and worlds/ in the source tree.
target_compile_definitions(tracklab_sim PRIVATE TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
