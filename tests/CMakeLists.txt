# One GoogleTest executable per test file; each area's CMakeLists names its files and the one
# layer they link: tracklab_add_gtests(LIBS lib... TESTS name...).
function(tracklab_add_gtests)
  cmake_parse_arguments(arg "" "" "LIBS;TESTS" ${ARGN})
  get_filename_component(area ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  foreach(name ${arg_TESTS})
    add_executable(${name} ${name}.cpp)
    target_precompile_headers(${name} REUSE_FROM tracklab_test_pch)
    target_compile_options(${name} PRIVATE ${TRACKLAB_TEST_PCH_FLAGS})
    target_link_libraries(${name} PRIVATE ${arg_LIBS} tracklab_test_support GTest::gtest
                                          GTest::gtest_main)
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

# Helpers every test may use (temporary folders); header-only, no tracklab layer.
add_library(tracklab_test_support INTERFACE)
target_include_directories(tracklab_test_support INTERFACE ${CMAKE_SOURCE_DIR})

# GoogleTest's header and the standard headers most tests include, compiled once for all 70-odd
# test programs instead of once each (about 2 s of every test's compile time, twice in CI).
# GCC 12's false positives on std::string's inlined memcpy (-Warray-bounds, -Wstringop-overflow,
# -Wstringop-overread at -O2) come back once <bits/char_traits.h> comes from a PCH, where it no
# longer counts as a system header (the same files compile clean without the PCH), so they are
# off for the test programs only; the libraries and the program keep them.
set(TRACKLAB_TEST_PCH_FLAGS "")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(TRACKLAB_TEST_PCH_FLAGS -Wno-array-bounds -Wno-stringop-overflow -Wno-stringop-overread)
endif()
add_executable(tracklab_test_pch support/pch_main.cpp)
target_compile_options(tracklab_test_pch PRIVATE ${TRACKLAB_TEST_PCH_FLAGS})
target_link_libraries(tracklab_test_pch PRIVATE GTest::gtest)
target_precompile_headers(tracklab_test_pch PRIVATE
  <gtest/gtest.h> <cmath> <filesystem> <fstream> <numbers> <sstream> <stdexcept> <string>
  <vector>)

foreach(area core robot physics experiment controllers render hardware session batch calibrate cli)
  add_subdirectory(${area})
endforeach()
