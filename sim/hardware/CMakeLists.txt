# The real robot's side: the ARCOS protocol, its transports (TCP, serial), the server that puts a
# served world behind it and the client backend. Links core alone: it cannot include physics.
add_library(tracklab_hardware STATIC
  arcos/arcos_backend.cpp arcos/packets.cpp arcos/protocol.cpp arcos/server.cpp arcos/session.cpp
  arcos/transport.cpp)
target_link_libraries(tracklab_hardware PUBLIC tracklab_core Threads::Threads)
