# ARCOS protocol, transports, server and client backend, on tracklab_hardware alone; the
# end-to-end test (arcos_sim_e2e_test) serves the Bullet robot through the session layer.
# arcos_server_test checks that a good client keeps its 100 ms wall-clock report cycle beside
# misbehaving ones (the fault as filed is a wall-clock stall): it runs alone.
set(TRACKLAB_SERIAL_TESTS arcos_server_test)
tracklab_add_gtests(LIBS tracklab_hardware
  TESTS arcos_loopback_test arcos_protocol_test arcos_server_test arcos_session_test
        arcos_transport_test)
tracklab_add_gtests(LIBS tracklab_session tracklab_serve TESTS arcos_sim_e2e_test)
# The first run on a real robot: caps, fence, deadline and the motors last, through the wire
# from the session layer to the RampRobot; the test plugins of tests/controllers drive it.
tracklab_add_gtests(LIBS tracklab_session TESTS arcos_safety_test)
add_dependencies(arcos_safety_test tracklab_controllers ctl_plugin_faulty ctl_plugin_sleepy)
# The position modes, sensors and commands around motion (RampRobot), and `serve`'s
# Bullet world with obstacles, sonar and bumpers driven by the project's own ARCOS client.
tracklab_add_gtests(LIBS tracklab_hardware TESTS arcos_motion_test)
tracklab_add_gtests(LIBS tracklab_session tracklab_serve TESTS arcos_served_world_test)
# The receiver fuzz target: built straight with clang++ (libFuzzer needs clang, the project may
# be built with gcc), then a bounded run over the committed seed corpus as a ctest.
find_program(TRACKLAB_CLANGXX NAMES clang++ clang++-14)
if(TRACKLAB_CLANGXX)
  set(fuzz_bin ${CMAKE_BINARY_DIR}/arcos_fuzz)
  set(fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/arcos_fuzz.cpp
      ${CMAKE_SOURCE_DIR}/sim/hardware/arcos/protocol.cpp ${CMAKE_SOURCE_DIR}/sim/hardware/arcos/packets.cpp)
  add_custom_command(OUTPUT ${fuzz_bin}
    COMMAND ${TRACKLAB_CLANGXX} -std=c++20 -g -O1 -Wall -Wextra -fsanitize=fuzzer,address,undefined
            -fno-sanitize-recover=undefined -I${CMAKE_SOURCE_DIR} ${fuzz_sources} -o ${fuzz_bin}
    DEPENDS ${fuzz_sources} ${CMAKE_SOURCE_DIR}/sim/hardware/arcos/protocol.hpp
            ${CMAKE_SOURCE_DIR}/sim/hardware/arcos/packets.hpp
    COMMENT "Building the ARCOS receiver fuzz target with clang++ (libFuzzer)")
  add_custom_target(arcos_fuzz ALL DEPENDS ${fuzz_bin})
  # Runs on a scratch copy so the committed corpus is only ever the seeds.
  add_test(NAME arcos_fuzz_receiver
    COMMAND sh -c "rm -rf fuzz_work && mkdir -p fuzz_work && cp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_corpus/* fuzz_work/ && ${fuzz_bin} -runs=300000 -max_len=1024 -timeout=10 fuzz_work"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(arcos_fuzz_receiver PROPERTIES LABELS hardware TIMEOUT 300)
else()
  message(STATUS "clang++ not found: the ARCOS fuzz target and its ctest are skipped")
endif()
# The branches no other test reaches. The client against a scripted robot on a
# socketpair (handshake faults, junk between reports); the server's pace on a hand-turned clock.
tracklab_add_gtests(LIBS tracklab_hardware TESTS arcos_backend_faults_test arcos_server_faults_test)
