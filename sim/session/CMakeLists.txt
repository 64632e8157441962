# The version outputs record (run.yaml, index.html): `git describe` of the tree at configure
# time, the project version alone without git.
set(TRACKLAB_VERSION_STRING ${PROJECT_VERSION})
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${CMAKE_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --tags --always --dirty
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE _tracklab_describe
                  RESULT_VARIABLE _tracklab_git_rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_tracklab_git_rc EQUAL 0 AND _tracklab_describe)
    set(TRACKLAB_VERSION_STRING "${PROJECT_VERSION} (git ${_tracklab_describe})")
  endif()
endif()
configure_file(version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
# Runs prepared from scenarios and carried out, comparisons, recording, the report page; the one
# layer that picks backends by name, so it links physics and hardware privately.
add_library(tracklab_session STATIC
  run_session.cpp backends.cpp comparison.cpp recording.cpp params_file.cpp report.cpp
  robot_check.cpp
  run_notes.cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
target_link_libraries(tracklab_session
  PUBLIC tracklab_experiment tracklab_hardware
  PRIVATE tracklab_physics tracklab_render yaml-cpp Threads::Threads)
