// Running the `tracklab` command as a user would (through the shell, stdout and stderr together)
// and reading what it wrote, for the tests in tests/cli.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include "tests/support/files.hpp"

namespace tracklab::test {

// What a command did: its exit code (-1 if it did not exit normally) and all it printed.
struct Result {
  int rc = -1;
  std::string output;  // stdout and stderr together
};

// Runs `prefix exe args` through /bin/sh and waits for it.
inline Result run_command(const std::string& exe, const std::string& args,
                          const std::string& prefix = "") {
  const std::string cmd = prefix + exe + " " + args + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p)) r.output += buf.data();
  const int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace tracklab::test
