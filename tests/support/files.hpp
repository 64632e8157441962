// Reading a file back whole, for comparing what a test's subject wrote.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace tracklab::test {

// The whole file, bytes as they are ("" if it cannot be read).
inline std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace tracklab::test
