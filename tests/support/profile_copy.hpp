// A scratch copy of the shipped Pioneer profile, edited by a test, with the URDF it names beside
// it; and the error loading a profile gives. For the robot tests that check what a bad value in
// the file is refused with.
#pragma once

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "sim/robot/profile.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab::test {

// The profile as shipped: robots/pioneer3dx/profile.yaml.
inline const std::filesystem::path kShippedProfile =
    std::filesystem::path(TRACKLAB_SOURCE_DIR) / "robots/pioneer3dx/profile.yaml";

class ProfileCopy {
 public:
  explicit ProfileCopy(const std::string& prefix) : dir_(prefix) {}

  // The shipped profile's text.
  static std::string shipped() { return slurp(kShippedProfile); }
  // Writes `text` as `name` in the scratch folder, with the shipped URDF beside it (a profile's
  // URDF is resolved from the profile's own folder); returns the file.
  std::filesystem::path write(const std::string& text, const std::string& name = "profile.yaml") {
    const std::filesystem::path file = dir_ / name;
    std::ofstream(file) << text;
    std::filesystem::copy_file(kShippedProfile.parent_path() / "pioneer3dx.urdf",
                               dir_ / "pioneer3dx.urdf",
                               std::filesystem::copy_options::overwrite_existing);
    return file;
  }
  // The shipped profile with the first occurrence of `from` replaced by `to`, written; a `from`
  // the profile does not hold fails the test.
  std::filesystem::path replace(const std::string& from, const std::string& to) {
    std::string text = shipped();
    const auto at = text.find(from);
    if (at == std::string::npos)
      throw std::runtime_error("the shipped profile has no '" + from + "'");
    text.replace(at, from.size(), to);
    return write(text);
  }
  const std::filesystem::path& dir() const { return dir_.path(); }

 private:
  TempDir dir_;
};

// What load_profile(file) throws, "" if it loads.
inline std::string profile_error(const std::filesystem::path& file) {
  try {
    load_profile(file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace tracklab::test
