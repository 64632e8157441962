cmake_minimum_required(VERSION 3.25)
project(tracklab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(TRACKLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TRACKLAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TRACKLAB_BUILD_BENCH "Build the benchmarks in bench/" ON)

add_compile_options(-Wall -Wextra)
if(TRACKLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
# Plugins land in one folder of the build tree so the host finds them without installing.
set(TRACKLAB_BUILD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
set(TRACKLAB_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_LIBDIR}/tracklab/plugins)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)

# Source-tree paths the tests and the app use to find the shipped robots and worlds.
set(TRACKLAB_SOURCE_DIR ${CMAKE_SOURCE_DIR})

add_subdirectory(controllers)
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(hardware)
add_subdirectory(app)

if(TRACKLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(TRACKLAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
