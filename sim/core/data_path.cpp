#include "sim/core/data_path.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "sim/core/format.hpp"

namespace tracklab {

namespace fs = std::filesystem;

std::vector<fs::path> data_search_path() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("TRACKLAB_DATA_PATH"))
    for (const std::string& d : split(env, ':'))
      if (!d.empty()) dirs.emplace_back(d);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    dirs.push_back(exe.parent_path().parent_path() / "share" / "tracklab");
    dirs.push_back(exe.parent_path() / "share" / "tracklab");
  }
  return dirs;
}

fs::path data_root() {
  std::string looked;
  for (const fs::path& d : data_search_path()) {
    std::error_code ec;
    if (fs::is_directory(d / "robots", ec)) return d;
    looked += (looked.empty() ? "" : ", ") + d.string();
  }
  throw std::runtime_error("cannot find tracklab's robots/ and worlds/ (looked in " + looked +
                           "); set TRACKLAB_DATA_PATH to the folder that holds them");
}

fs::path default_profile_path() {
  return data_root() / "robots" / "pioneer3dx" / "profile.yaml";
}

}  // namespace tracklab
