# The real robot's side: the ARCOS protocol, its transports (TCP, serial), the server that puts a
# simulated robot behind it and the client backend. Depends on the backend interface headers
# (sim/backend.hpp, sim/types.hpp) only, never on the simulator library.
file(GLOB TRACKLAB_HARDWARE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/arcos/*.cpp)
add_library(tracklab_hardware STATIC ${TRACKLAB_HARDWARE_SOURCES})
target_include_directories(tracklab_hardware PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tracklab_hardware PUBLIC tracklab::abi Threads::Threads)
