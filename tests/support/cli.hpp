// The CLI tests' common ground: the program under test, the shipped worlds, a run's temporary
// log (core's own naming rule, not a copy of it), and a fixture with a scratch folder.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <system_error>

#include "sim/core/atomic_file.hpp"
#include "tests/support/command.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/wait.hpp"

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

// A CLI test with a scratch folder of its own: tmp_ (removed with its contents), dir_ its path.
class CliTest : public ::testing::Test {
 protected:
  TempDir tmp_{"tracklab_cli"};
  std::filesystem::path dir_ = tmp_.path();
};

// The helpers the CLI test files share, in one `using namespace tracklab::test::cli;` (not
// `tracklab(args)` itself: at file scope that name would clash with namespace tracklab).
namespace cli {
using test::CliTest;
using test::logging;
using test::Result;
using test::run_command;
using test::slurp;
using test::temp_log;
using test::TempDir;
using test::wait_until;
}  // namespace cli

}  // namespace tracklab::test
