# The `tracklab` command: option parsing and printing over the session layer, one file per
# subcommand (cmd_<name>.cpp defining add_<name>_command, listed in TRACKLAB_COMMANDS).
set(TRACKLAB_COMMANDS identify run compare sweep tune bench reproduce controllers plot serve robot
                      excite calibrate replay)
set(command_list "")
set(cli_sources main.cpp exit_guard.cpp options.cpp workers.cpp)
foreach(name ${TRACKLAB_COMMANDS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_${name}.cpp)
    string(APPEND command_list "TRACKLAB_COMMAND(${name})\n")
    list(APPEND cli_sources cmd_${name}.cpp)
  endif()
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/command_list.inc CONTENT "${command_list}")

add_executable(tracklab ${cli_sources})
target_include_directories(tracklab PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tracklab PRIVATE tracklab_batch tracklab_serve tracklab_calibrate CLI11::CLI11 Threads::Threads)
if(TARGET tracklab_mpi)  # MPI found: `mpirun tracklab sweep` spreads the runs over ranks
  target_link_libraries(tracklab PRIVATE tracklab_mpi)
endif()
install(TARGETS tracklab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The built-in controllers are loaded at run time, so building the command builds them too.
add_dependencies(tracklab tracklab_controllers)
