// The CLI tests' common ground: the program under test, the shipped worlds, and a run's
// temporary log (core's own naming rule, not a copy of it).
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

#include "core/atomic_file.hpp"
#include "tests/support/command.hpp"

namespace tracklab::test {

#ifdef TRACKLAB_EXE
// `tracklab ARGS` through the shell, optionally behind `prefix` (an env assignment, mpirun).
inline Result tracklab(const std::string& args, const std::string& prefix = "") {
  return run_command(TRACKLAB_EXE, args, prefix);
}
#endif

// A scenario shipped in worlds/, by file name.
inline std::string world(const std::string& name) {
  return (std::filesystem::path(TRACKLAB_SOURCE_DIR) / "worlds" / name).string();
}

// The temporary of `target` (log.csv) an unfinished run is writing in `dir`, or "".
inline std::filesystem::path temp_log(const std::filesystem::path& dir,
                                      const std::string& target = "log.csv") {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (is_temporary_of(e.path().filename().string(), target)) return e.path();
  return {};
}

// Whether a run in `dir` is under way: its temporary log holds rows after the header (the
// header is 113 bytes; a row about 200).
inline bool logging(const std::filesystem::path& dir) {
  const std::filesystem::path t = temp_log(dir);
  std::error_code ec;
  return !t.empty() && std::filesystem::file_size(t, ec) > 400 && !ec;
}

}  // namespace tracklab::test
