// Where the shipped robots/ and worlds/ are, for a build tree and an install alike: nothing
// compiled in points at the source folder.
#pragma once

#include <filesystem>
#include <vector>

namespace tracklab {

// The folders searched, in order: each entry of $TRACKLAB_DATA_PATH (colon-separated), then
// <exe>/../share/tracklab (an install) and <exe>/share/tracklab (the build tree, where CMake
// links robots/ and worlds/), <exe> being the folder of the running program.
std::vector<std::filesystem::path> data_search_path();

// The first folder of data_search_path() that holds robots/; throws listing where it looked.
std::filesystem::path data_root();

// The Pioneer 3-DX profile every command defaults to: data_root()/robots/pioneer3dx/profile.yaml.
std::filesystem::path default_profile_path();

}  // namespace tracklab
