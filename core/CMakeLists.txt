# Types, angles, the Backend / GroundTruth interface, atomic files, number formatting, data paths.
add_library(tracklab_core STATIC angle.cpp atomic_file.cpp data_path.cpp format.cpp)
target_include_directories(tracklab_core PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}>)
