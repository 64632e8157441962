# The `tracklab` command: one file per subcommand (cmd_<name>.cpp defining add_<name>_command).
# The list of subcommands is generated from the files present, so adding one is adding a file.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB cmd_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
set(TRACKLAB_COMMAND_LIST "")
foreach(src ${cmd_sources})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^cmd_" "" name ${name})
  string(APPEND TRACKLAB_COMMAND_LIST "TRACKLAB_COMMAND(${name})\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/command_list.inc CONTENT "${TRACKLAB_COMMAND_LIST}")

add_executable(tracklab ${app_sources})
target_include_directories(tracklab PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(tracklab PRIVATE
  TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TRACKLAB_BUILD_PLUGIN_DIR="${TRACKLAB_BUILD_PLUGIN_DIR}")
target_link_libraries(tracklab PRIVATE tracklab_sim CLI11::CLI11 Threads::Threads)
foreach(lib tracklab_render tracklab_hardware)
  if(TARGET ${lib})
    target_link_libraries(tracklab PRIVATE ${lib})
  endif()
endforeach()
install(TARGETS tracklab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The built-in controllers are loaded at run time, so building the app builds them too.
if(TARGET tracklab_controllers)
  add_dependencies(tracklab tracklab_controllers)
endif()
