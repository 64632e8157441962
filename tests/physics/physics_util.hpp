// Helpers shared by the sim_physics_* tests: a scratch folder for generated URDFs and profiles.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace tracklab::test {

inline std::filesystem::path pioneer_urdf() {
  return std::filesystem::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/pioneer3dx.urdf";
}

inline std::filesystem::path pioneer_profile() {
  return std::filesystem::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/profile.yaml";
}

// A per-test folder under the build tree, emptied at creation.
inline std::filesystem::path scratch_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::path(TRACKLAB_BINARY_DIR) / "test-scratch" /
             (std::string(info->test_suite_name()) + "." + info->name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::filesystem::path write_file(const std::filesystem::path& path,
                                        const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace tracklab::test
