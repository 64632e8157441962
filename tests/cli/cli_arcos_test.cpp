// The same controller, the same command line, the same logs on a robot behind ARCOS: `tracklab
// run --backend arcos` drives `tracklab serve` over loopback TCP through the paper's square.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::test::TempDir;

namespace {

std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run(const std::string& args) {
  const int status = std::system((std::string(TRACKLAB_EXE) + " " + args).c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// ISE against odometry, the one source both backends have, from a metrics.json.
std::array<double, 4> odometry_ise(const fs::path& metrics) {
  const std::string text = slurp(metrics);
  const std::regex re(
      "\"ise\": \\{\"truth\": (?:null|\\{[^}]*\\}), \"odometry\": \\{\"e_x\": ([^,]+), \"e_y\": "
      "([^,]+), \"e_v\": ([^,]+), \"e_w\": ([^}]+)\\}");
  std::smatch m;
  if (!std::regex_search(text, m, re)) ADD_FAILURE() << "no odometry ISE in " << metrics;
  std::array<double, 4> out{};
  for (int i = 0; i < 4 && m.size() == 5; ++i) out[i] = std::stod(m[i + 1]);
  return out;
}

TEST(Arcos, SquareThroughTheServerMatchesTheDirectSimulation) {
  const TempDir tmp("tracklab_arcos");
  const fs::path dir = tmp.path();
  const std::string port = std::to_string(20000 + getpid() % 20000);
  const pid_t server = fork();
  ASSERT_GE(server, 0);
  if (server == 0) {
    // Real time, as MobileSim serves: the server is paced by the wall clock, and a command's trip
    // through the sockets adds its wall-clock milliseconds, times the speed-up, to the latency in
    // simulated time. At 4x that moved lacr's e_v by up to 20 %; at 1x it is a few ms of 100.
    execl(TRACKLAB_EXE, TRACKLAB_EXE, "serve", "--listen", ("127.0.0.1:" + port).c_str(), "--speed",
          "1", "--duration", "120", static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let it listen

  const std::string common = " --controller lacr --trajectory square --no-plots --out ";
  const int rc_arcos =
      run("run --backend arcos --connect 127.0.0.1:" + port + common + (dir / "arcos").string());
  kill(server, SIGINT);
  int status = 0;
  waitpid(server, &status, 0);
  ASSERT_EQ(rc_arcos, 0);
  ASSERT_EQ(run("run" + common + (dir / "sim").string()), 0);

  // Same columns; the hardware log leaves the ground-truth columns empty.
  const std::string log = slurp(dir / "arcos/log.csv");
  const std::string header = log.substr(0, log.find('\n'));
  EXPECT_EQ(header, slurp(dir / "sim/log.csv").substr(0, header.size()));
  const std::size_t row_start = log.find('\n') + 1;
  const std::string second_row = log.substr(row_start, log.find('\n', row_start) - row_start);
  EXPECT_NE(second_row.find(",,,,"), std::string::npos) << second_row;

  const auto a = odometry_ise(dir / "arcos/metrics.json");
  const auto s = odometry_ise(dir / "sim/metrics.json");
  const char* names[] = {"e_x", "e_y", "e_v", "e_w"};
  for (int i = 0; i < 4; ++i) {
    // The link adds the cycle's alignment between report and command; the bound, 20 %.
    EXPECT_NEAR(a[i], s[i], 0.2 * s[i]) << names[i];
  }
}

}  // namespace
