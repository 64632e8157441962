# One GoogleTest executable per tests/<area>/*_test.cpp file; an area's CMakeLists calls
# tracklab_add_gtests(<libraries>) and adds files without touching this.
function(tracklab_add_gtests)
  get_filename_component(area ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      TRACKLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}" TRACKLAB_BINARY_DIR="${CMAKE_BINARY_DIR}"
      TRACKLAB_BUILD_PLUGIN_DIR="${TRACKLAB_BUILD_PLUGIN_DIR}")
    # Tests paced by the wall clock (TRACKLAB_SERIAL_TESTS) run alone, not beside another test.
    set(serial "")
    if(name IN_LIST TRACKLAB_SERIAL_TESTS)
      set(serial RUN_SERIAL TRUE)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${area} ${serial})
  endforeach()
endfunction()

foreach(area sim controllers render hardware app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
