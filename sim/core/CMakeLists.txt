# Types, angles, the Backend / GroundTruth interface, atomic files, CSV, folder locks, number
# formatting, data paths, the YAML loader and its duplicate-key check, edit distance.
add_library(tracklab_core STATIC angle.cpp atomic_file.cpp csv.cpp data_path.cpp edit_distance.cpp
  folder_lock.cpp format.cpp yaml_keys.cpp obstacle.cpp)
target_include_directories(tracklab_core PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}>)
target_link_libraries(tracklab_core PRIVATE yaml-cpp)
