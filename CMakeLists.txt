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
# lld, where installed (scripts/install-deps --test), links every target, and above all the 70-odd
# test programs, about three times faster than ld.bfd. Checked at every configure, so installing
# it later takes effect. Not with GCC's link-time optimisation: GCC's LTO objects carry GCC's
# intermediate code only, which lld cannot read, so it would link libraries with no code in them
# (python/CMakeLists.txt keeps pybind11 from adding -flto for the same reason).
include(CheckLinkerFlag)
unset(TRACKLAB_HAVE_LLD CACHE)
if(NOT (CMAKE_INTERPROCEDURAL_OPTIMIZATION AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU"))
  check_linker_flag(CXX -fuse-ld=lld TRACKLAB_HAVE_LLD)
endif()
if(TRACKLAB_HAVE_LLD)
  add_link_options(-fuse-ld=lld)
endif()
if(TRACKLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12 under ASan reports std::regex's std::function members "may be used uninitialized"
  # (<bits/std_function.h>, 70 lines over the test programs; the release build is clean).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wno-maybe-uninitialized>)
  endif()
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
# Optional: sweeps over MPI ranks (Open MPI); without it the build has threads only. Off under
# the sanitizers: Open MPI's memory hooks and its lifetime allocations are not ASan's to judge.
option(TRACKLAB_WITH_MPI "Build sweeps over MPI ranks when Open MPI is found" ON)
if(TRACKLAB_WITH_MPI AND NOT TRACKLAB_SANITIZE)
  find_package(MPI COMPONENTS CXX)
endif()
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)

# The plugin ABI and the built-in controllers, the renderer, then the simulation's layers under
# sim/ (sim/CMakeLists.txt draws how they depend on each other).
add_subdirectory(controllers)
add_subdirectory(render)
add_subdirectory(sim)

# The Python module (python/): on when pybind11 and Debian's Python 3 headers are there. Always
# /usr/bin/python3 unless told otherwise: Debian's numpy, pytest and matplotlib are for it.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 CONFIG)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(_tracklab_python_default ON)
else()
  set(_tracklab_python_default OFF)
endif()
option(TRACKLAB_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-dev)"
       ${_tracklab_python_default})

# The shipped robots/ and worlds/: linked into the build tree's share/tracklab (found there by
# sim/core/data_path.cpp next to the executable) and installed under share/tracklab.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/tracklab)
foreach(d robots worlds)
  file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${d} ${CMAKE_BINARY_DIR}/share/tracklab/${d} SYMBOLIC)
  install(DIRECTORY ${d} DESTINATION ${CMAKE_INSTALL_DATADIR}/tracklab COMPONENT runtime)
endforeach()

if(TRACKLAB_BUILD_TESTS)
  enable_testing()
endif()
if(TRACKLAB_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(TRACKLAB_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(TRACKLAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()
