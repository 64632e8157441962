// `tracklab tune` as a user runs it: tune, then `run --params tuned.yaml` reproduces the best
// evaluation bit for bit; --params on compare goes to its own controller; Ctrl-C keeps the best
// so far; bad input is refused.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "tests/support/cli.hpp"
#include "tests/support/command.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::test::Result;
using tracklab::test::run_command;
using tracklab::test::slurp;
using tracklab::test::TempDir;

namespace {

using tracklab::test::tracklab;  // in here: a global one would clash with namespace tracklab

// The number after `"key": ` following `after` in a metrics.json.
double json_number(const std::string& text, const std::string& after, const std::string& key) {
  const auto at = text.find(after);
  const auto k = text.find("\"" + key + "\": ", at);
  if (at == std::string::npos || k == std::string::npos) return NAN;
  return std::strtod(text.c_str() + k + key.size() + 4, nullptr);
}

// `key: value` of a YAML line.
std::string yaml_value(const std::string& text, const std::string& key) {
  const auto k = text.find("\n  " + key + ": ");
  if (k == std::string::npos) return "";
  const auto start = k + key.size() + 5;
  return text.substr(start, text.find('\n', start) - start);
}

class CliTune : public ::testing::Test {
 protected:
  std::string world(const char* name) const {
    return (fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / name).string();
  }
  TempDir tmp_{"tracklab_cli_tune"};
  fs::path dir_ = tmp_.path();
};

// The first 15 s of the square: a side and the first corner, so every gain matters.
TEST_F(CliTune, RunWithTunedParamsReproducesTheBestEvaluation) {
  const std::string out = (dir_ / "t").string();
  const Result t = tracklab("tune --config " + world("paper-square.yaml") +
                            " --controller lacr --params k_x,k_theta,k3,k4 --objective "
                            "'ise.truth.e_x + ise.truth.e_y' --duration 15 --budget 10 --jobs 1 "
                            "--no-plots --out " +
                            out);
  ASSERT_EQ(t.rc, 0) << t.output;
  EXPECT_NE(t.output.find("default"), std::string::npos) << t.output;
  const std::string tuned = slurp(dir_ / "t/tuned.yaml");
  const double best = std::strtod(yaml_value(tuned, "value").c_str(), nullptr);
  const double start = std::strtod(yaml_value(tuned, "default_value").c_str(), nullptr);
  EXPECT_LE(best, start) << tuned;
  const Result r = tracklab("run --config " + world("paper-square.yaml") +
                            " --duration 15 --no-plots --params " + out + "/tuned.yaml --out " +
                            (dir_ / "r").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string m = slurp(dir_ / "r/metrics.json");
  const double e_x = json_number(m, "\"truth\"", "e_x"), e_y = json_number(m, "\"truth\"", "e_y");
  // The same scenario and gains: the same run, so the same sum to the last bit.
  EXPECT_EQ(e_x + e_y, best) << m << "\n" << tuned;
  // The run really used the tuned gains (the file's text is what run.yaml records).
  const std::string run = slurp(dir_ / "r/run.yaml");
  EXPECT_NE(run.find("k3: " + yaml_value(tuned, "k3")), std::string::npos) << run << tuned;

  // compare: the file's gains on lacr only; pi keeps its own k_x.
  const Result c = tracklab("compare --config " + world("paper-square.yaml") +
                            " --controllers lacr,pi --duration 2 --no-plots --params " + out +
                            "/tuned.yaml --out " + (dir_ / "c").string());
  ASSERT_EQ(c.rc, 0) << c.output;
  EXPECT_NE(slurp(dir_ / "c/lacr/run.yaml").find("k_x: " + yaml_value(tuned, "k_x")),
            std::string::npos);
  EXPECT_NE(slurp(dir_ / "c/pi/run.yaml").find("k_x: 0.9"), std::string::npos);

  // A run of another controller refuses the file.
  const Result wrong = tracklab("run --config " + world("paper-square.yaml") +
                                " --controller pi --duration 1 --no-plots --params " + out +
                                "/tuned.yaml --out " + (dir_ / "w").string());
  EXPECT_EQ(wrong.rc, 1);
  EXPECT_NE(wrong.output.find("its gains are for 'lacr'"), std::string::npos) << wrong.output;
}

TEST_F(CliTune, RefusesBadInputBeforeRunning) {
  const std::string base = "tune --config " + world("paper-square.yaml") +
                           " --controller lacr --duration 1 --out " + (dir_ / "x").string();
  const std::pair<const char*, const char*> cases[] = {
      {" --params k3 --objective 'ise.truth.e_q'", "unknown metric 'ise.truth.e_q'"},
      {" --params k3,zz --objective ise.truth.e_x", "no parameter 'zz'"},
      {" --params ref_estimate --objective ise.truth.e_x", "is a choice"},
      {" --params k3 --objective ise.truth.e_x --algorithm newton", "--algorithm newton"},
      {" --params k3 --objective ise.truth.e_x --budget 0", "--budget 0"},
      {" --params k3 --objective ise.truth.e_x --aggregate median", "--aggregate median"},
  };
  for (const auto& [args, needle] : cases) {
    const Result r = tracklab(base + args);
    EXPECT_EQ(r.rc, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "x/history.csv")) << args;
  }
}

// SIGINT during the search: the best so far is still written, marked, and the exit code is 130.
TEST_F(CliTune, InterruptKeepsTheBestSoFar) {
  const std::string out = (dir_ / "i").string();
  const std::string config = world("paper-square.yaml");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execl(TRACKLAB_EXE, TRACKLAB_EXE, "tune", "--config", config.c_str(), "--controller", "lacr",
          "--params", "k_x,k3", "--objective", "ise.truth.e_x", "--duration", "3", "--budget",
          "100000", "--no-plots", "--out", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // history.csv appears after the first evaluation.
  for (int i = 0; i < 1200 && !fs::exists(dir_ / "i/history.csv"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string tuned = slurp(dir_ / "i/tuned.yaml");
  EXPECT_NE(tuned.find("interrupted: true"), std::string::npos) << tuned;
  EXPECT_NE(tuned.find("INTERRUPTED"), std::string::npos) << tuned;
  EXPECT_NE(tuned.find("  k3: "), std::string::npos) << tuned;
}

}  // namespace
