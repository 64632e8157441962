// `tracklab run --backend arcos` against an ARCOS server in this process (the hand-calculable
// RampRobot behind it), so the test sees what reached the robot: Ctrl-C, SIGTERM and SIGHUP
// each end the run with the robot commanded to stop and the connection closed by CLOSE (not by
// the process dying), exit code 130, the log kept and the metrics marked. And the client's
// command-line paths that need no robot: --dry-run, serve --robots N on consecutive ports.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "sim/hardware/arcos/server.hpp"
#include "sim/hardware/arcos/transport.hpp"
#include "tests/hardware/served_ramp.hpp"
#include "tests/support/command.hpp"
#include "tests/support/process.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/wait.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using tracklab::test::Process;
using tracklab::test::slurp;
using tracklab::test::TempDir;
using tracklab::test::wait_until;

namespace tracklab::arcos {
namespace {

using testing::ServedRamp;

class Signals : public ::testing::TestWithParam<int> {};

TEST_P(Signals, EndTheRunWithTheRobotStopped) {
  const int sig = GetParam();
  ServedRamp served;
  const TempDir tmp("tracklab_cli_safety");
  const fs::path out = tmp / "run";
  Process run({TRACKLAB_EXE, "run", "--backend", "arcos", "--connect",
               "127.0.0.1:" + std::to_string(served.port), "--controller", "pi", "--trajectory",
               "line", "--set", "trajectory.size=1000", "--duration", "100000", "--no-plots",
               "--out", out.string()});
  // Under way: the controller has the robot driving (pi on the line commands v > 0 at once).
  ASSERT_TRUE(wait_until([&] { return served.robot.target().v > 0.05; }, 60s))
      << run.output() << served.all();
  ASSERT_TRUE(served.robot.enabled());
  const int rc = run.signal_and_wait(sig, 30s);
  EXPECT_FALSE(run.killed_by_signal()) << "signal " << sig << " killed the run:\n" << run.output();
  EXPECT_EQ(rc, 130) << run.output();
  // The stop reached the robot from the client, before the connection closed.
  EXPECT_TRUE(wait_until([&] { return served.logged("client sent CLOSE"); }, 5s)) << served.all();
  EXPECT_EQ(served.robot.target().v, 0);
  EXPECT_EQ(served.robot.target().w, 0);
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_NE(run.output().find("the robot was stopped"), std::string::npos) << run.output();
  EXPECT_NE(slurp(out / "metrics.json").find("\"interrupted\": true"), std::string::npos);
  const std::string log = slurp(out / "log.csv");
  EXPECT_GT(std::count(log.begin(), log.end(), '\n'), 1) << "rows were logged";
}

INSTANTIATE_TEST_SUITE_P(IntTermHup, Signals, ::testing::Values(SIGINT, SIGTERM, SIGHUP),
                         [](const auto& info) {
                           return std::string(info.param == SIGINT    ? "SIGINT"
                                              : info.param == SIGTERM ? "SIGTERM"
                                                                      : "SIGHUP");
                         });

// `tracklab ARGS` with a pseudo-terminal as its controlling terminal (stdin, stdout and
// stderr), as a user at a terminal runs it; what it writes is read into screen().
class PtyRun {
 public:
  explicit PtyRun(std::vector<std::string> args) {
    if (::openpty(&master_, &slave_, nullptr, nullptr, nullptr) != 0)
      throw std::runtime_error("openpty failed");
    args.insert(args.begin(), TRACKLAB_EXE);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::setsid();
      ::ioctl(slave_, TIOCSCTTY, 0);
      ::dup2(slave_, 0), ::dup2(slave_, 1), ::dup2(slave_, 2);
      ::close(master_);
      if (slave_ > 2) ::close(slave_);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    reader_ = std::thread([this] {
      while (!done_) {
        pollfd p{master_, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        char buf[512];
        const ssize_t n = ::read(master_, buf, sizeof buf);
        if (n <= 0) return;
        std::lock_guard l(m_);
        screen_.append(buf, static_cast<std::size_t>(n));
      }
    });
  }
  ~PtyRun() {
    if (!ended_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    done_ = true;
    reader_.join();
    ::close(master_);
    ::close(slave_);
  }
  bool seen(const std::string& s) {
    std::lock_guard l(m_);
    return screen_.find(s) != std::string::npos;
  }
  std::string screen() {
    std::lock_guard l(m_);
    return screen_;
  }
  void type(const std::string& keys) {
    EXPECT_EQ(::write(master_, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  }
  // The exit code; -1 if the program did not end within `limit` (or ended by a signal).
  int wait(std::chrono::seconds limit) {
    int status = 0;
    ended_ = wait_until([&] { return ::waitpid(pid_, &status, WNOHANG) == pid_; }, limit);
    if (!ended_ || !WIFEXITED(status)) return -1;
    return WEXITSTATUS(status);
  }
  termios terminal() const {
    termios t{};
    ::tcgetattr(slave_, &t);
    return t;
  }

 private:
  int master_ = -1, slave_ = -1;
  pid_t pid_ = -1;
  bool ended_ = false;
  std::mutex m_;
  std::string screen_;
  std::atomic<bool> done_{false};
  std::thread reader_;
};

// On a terminal a key stops the robot as Ctrl-C does: the progress line says so; a `q` written
// to the terminal ends the run with the stop sent (CLOSE after VEL 0, exit 130, the log kept),
// and the terminal is back in its own mode (echo, line editing) afterwards.
TEST(CliSafety, AKeyOnTheTerminalStopsTheRobotAndTheTerminalIsRestored) {
  ServedRamp served;
  const TempDir tmp("tracklab_cli_safety");
  const fs::path out = tmp / "key";
  PtyRun run({"run", "--backend", "arcos", "--connect", "127.0.0.1:" + std::to_string(served.port),
              "--controller", "pi", "--trajectory", "line", "--set", "trajectory.size=1000",
              "--duration", "100000", "--no-plots", "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return served.robot.target().v > 0.05; }, 60s))
      << run.screen() << served.all();
  EXPECT_TRUE(wait_until([&] { return run.seen("any key stops the robot"); }, 30s)) << run.screen();
  run.type("q");
  EXPECT_EQ(run.wait(30s), 130) << "the key did not stop the run:\n" << run.screen();
  EXPECT_TRUE(wait_until([&] { return served.logged("client sent CLOSE"); }, 5s)) << served.all();
  EXPECT_EQ(served.robot.target().v, 0);
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_TRUE(run.seen("the robot was stopped")) << run.screen();
  EXPECT_NE(slurp(out / "metrics.json").find("\"interrupted\": true"), std::string::npos);
  const termios after = run.terminal();
  EXPECT_NE(after.c_lflag & ICANON, 0u) << "line editing not restored";
  EXPECT_NE(after.c_lflag & ECHO, 0u) << "echo not restored";
}

// --rehearse runs the command against the simulated Pioneer served in the process first and
// says what the real run would do. Asked on a terminal, "n" leaves the real robot untouched
// (exit 5: no client ever connected to it); --yes goes ahead without asking; without a terminal
// and without --yes it refuses before anything is connected.
TEST(CliSafety, TheRehearsalAsksBeforeTheRealRobotIsConnected) {
  ServedRamp served;
  const TempDir tmp("tracklab_cli_safety");
  const std::string connect = "127.0.0.1:" + std::to_string(served.port);
  const std::vector<std::string> common{"run",   "--backend",    "arcos",     "--connect",
                                        connect, "--controller", "pi",        "--trajectory",
                                        "line",  "--duration",   "2",         "--max-v",
                                        "0.25",  "--no-plots",   "--rehearse"};
  {
    std::vector<std::string> args = common;
    args.insert(args.end(), {"--out", (tmp / "no").string()});
    PtyRun run(args);
    ASSERT_TRUE(wait_until([&] { return run.seen("Drive the real robot now? [y/N]"); }, 60s))
        << run.screen();
    EXPECT_TRUE(run.seen("rehearsal on the simulated Pioneer (lockstep): complete at t = 2.0 s"))
        << run.screen();
    EXPECT_TRUE(run.seen("peak |v| sent 0.250 m/s")) << run.screen();
    EXPECT_TRUE(run.seen("fence -1,-1,1.6,1: smallest margin")) << run.screen();
    run.type("n\n");
    EXPECT_EQ(run.wait(30s), 5) << run.screen();
    EXPECT_EQ(served.server.status(0).clients, 0u) << "the real robot was connected";
  }
  const auto refused = test::run_command(
      TRACKLAB_EXE, "run --backend arcos --connect " + connect +
                        " --controller pi --trajectory line --duration 2 --no-plots --rehearse "
                        "--out " +
                        (tmp / "refused").string() + " < /dev/null");
  EXPECT_EQ(refused.rc, 1) << refused.output;
  EXPECT_NE(refused.output.find("--rehearse: no terminal to confirm on; add --yes"),
            std::string::npos)
      << refused.output;
  EXPECT_EQ(served.server.status(0).clients, 0u);
  std::string yes_args;
  for (std::size_t i = 1; i < common.size(); ++i) yes_args += " " + common[i];
  const auto yes = test::run_command(
      TRACKLAB_EXE, "run" + yes_args + " --yes --out " + (tmp / "yes").string() + " < /dev/null");
  EXPECT_EQ(yes.rc, 0) << yes.output;
  EXPECT_NE(yes.output.find("rehearsal on the simulated Pioneer"), std::string::npos) << yes.output;
  EXPECT_EQ(served.server.status(0).clients, 1u);
  EXPECT_TRUE(fs::exists(tmp / "yes/log.csv"));
}

// `excite` on the same robot: a turn in place held for 100 s (no floor needed), written to `dir`.
fs::path long_turn(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path p = dir / "turn.yaml";
  std::ofstream(p) << "name: turn\nperiod: 0.1\nsegments:\n"
                      "  - {type: step, w: 0.5, hold: 100, rest: 1}\n";
  return p;
}

// Ctrl-C during an excitation: the stop sent (CLOSE after RVEL 0), exit 130, nothing recorded.
TEST(CliSafety, CtrlCStopsAnExcitationAndNothingIsRecorded) {
  ServedRamp served;
  const TempDir tmp("tracklab_cli_safety");
  const fs::path out = tmp / "excite";
  Process run({TRACKLAB_EXE, "excite", "--backend", "arcos", "--connect",
               "127.0.0.1:" + std::to_string(served.port), "--plan",
               long_turn(tmp / "plan").string(), "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return served.robot.target().w > 0.05; }, 60s))
      << run.output() << served.all();
  const int rc = run.signal_and_wait(SIGINT, 30s);
  EXPECT_FALSE(run.killed_by_signal()) << run.output();
  EXPECT_EQ(rc, 130) << run.output();
  EXPECT_TRUE(wait_until([&] { return served.logged("client sent CLOSE"); }, 5s)) << served.all();
  EXPECT_EQ(served.robot.target().w, 0);
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_NE(run.output().find("the robot was stopped"), std::string::npos) << run.output();
  EXPECT_FALSE(fs::exists(out / "excite.csv"));
}

// On a terminal a key stops an excitation as Ctrl-C does, and excite says so when it starts.
TEST(CliSafety, AKeyOnTheTerminalStopsAnExcitation) {
  ServedRamp served;
  const TempDir tmp("tracklab_cli_safety");
  const fs::path out = tmp / "excite";
  PtyRun run({"excite", "--backend", "arcos", "--connect",
              "127.0.0.1:" + std::to_string(served.port), "--plan",
              long_turn(tmp / "plan").string(), "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return served.robot.target().w > 0.05; }, 60s))
      << run.screen() << served.all();
  EXPECT_TRUE(run.seen("any key stops the robot")) << run.screen();
  run.type("q");
  EXPECT_EQ(run.wait(30s), 130) << "the key did not stop the excitation:\n" << run.screen();
  EXPECT_TRUE(wait_until([&] { return served.logged("client sent CLOSE"); }, 5s)) << served.all();
  EXPECT_EQ(served.robot.target().w, 0);
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_FALSE(fs::exists(out / "excite.csv"));
  const termios after = run.terminal();
  EXPECT_NE(after.c_lflag & ICANON, 0u) << "line editing not restored";
}

// A controller error mid-run on the ARCOS backend: the robot is stopped by the client (CLOSE
// after VEL 0), the command exits non-zero naming the plugin, the log is kept.
TEST(CliSafety, ControllerErrorStopsTheRobotThroughTheProtocol) {
  ServedRamp served;
  const TempDir tmp("tracklab_cli_safety");
  const std::string faulty =
      std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_faulty.so";
  const auto r = test::run_command(
      TRACKLAB_EXE, "run --backend arcos --connect 127.0.0.1:" + std::to_string(served.port) +
                        " --controller " + faulty +
                        " --set controller.mode=throw --duration 5 --no-plots --out " +
                        (tmp / "f").string());
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("compute exploded"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the robot was stopped"), std::string::npos) << r.output;
  EXPECT_TRUE(wait_until([&] { return served.logged("client sent CLOSE"); }, 5s)) << served.all();
  EXPECT_EQ(served.robot.target().v, 0);
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_TRUE(fs::exists(tmp / "f/log.csv"));
}

// --dry-run from the command line: the packets are printed, decoded, and nothing is opened
// (port 1 has no server: any connection attempt would fail the run).
TEST(CliSafety, DryRunPrintsThePacketsAndOpensNothing) {
  const TempDir tmp("tracklab_cli_safety");
  const auto r = test::run_command(TRACKLAB_EXE,
                                   "run --backend arcos --dry-run --connect 127.0.0.1:1 "
                                   "--controller pi --trajectory line --duration 0.3 --no-plots "
                                   "--out " +
                                       (tmp / "d").string());
  EXPECT_EQ(r.rc, 0) << r.output;
  // (The handshake's SYNC0-2 share IDs 0-2 with PULSE, OPEN and CLOSE and are printed so.)
  for (const char* s : {"dry run: nothing is opened", "would send CONFIG 1", "would send ENABLE 1",
                        "would send VEL", "would send RVEL"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << " in:\n" << r.output;
  // The run ends with the stop: VEL 0, RVEL 0, ENABLE 0, CLOSE, in that order, last.
  const auto stop = r.output.rfind("would send VEL 0 ");
  ASSERT_NE(stop, std::string::npos) << r.output;
  const auto rvel = r.output.find("would send RVEL 0 ", stop);
  const auto disable = r.output.find("would send ENABLE 0 ", stop);
  const auto close = r.output.find("would send CLOSE ", stop);
  EXPECT_LT(stop, rvel);
  EXPECT_LT(rvel, disable);
  EXPECT_LT(disable, close);
  EXPECT_NE(close, std::string::npos) << r.output;
  // activate()'s VEL 0; 0.3 s at T = 0.1: four periods, each a VEL and an RVEL; the stop's VEL 0.
  std::size_t vels = 0;
  for (std::size_t at = 0; (at = r.output.find("would send VEL ", at)) != std::string::npos; ++at)
    ++vels;
  EXPECT_EQ(vels, 1u + 4u + 1u) << r.output;
}

// serve --robots 3 --listen HOST:P serves robots 0, 1, 2 on P, P+1, P+2. P is a port the kernel
// gave this test with the two after it free a moment ago; if another program takes one in
// between, serve fails to bind and the test tries another.
TEST(CliSafety, ServeRobotsAreOnConsecutivePorts) {
  for (int attempt = 0; attempt < 5; ++attempt) {
    int base = 0;
    {
      TcpListener a("127.0.0.1", 0);
      base = a.port();
      if (base + 2 > 65535) continue;
      try {
        TcpListener b("127.0.0.1", base + 1), c("127.0.0.1", base + 2);
      } catch (const std::exception&) {
        continue;
      }
    }
    Process serve({TRACKLAB_EXE, "serve", "--listen", "127.0.0.1:" + std::to_string(base),
                   "--robots", "3", "--physics", "firmware"});
    std::vector<int> ports;
    for (int i = 0; i < 3; ++i) {
      auto m = serve.wait_for(std::regex("robot " + std::to_string(i) +
                                         " \\(port \\d+\\): listening on 127\\.0\\.0\\.1:(\\d+)"),
                              30s);
      if (m.empty()) break;
      ports.push_back(std::stoi(m[1]));
    }
    if (ports.size() < 3 && serve.output().find("ddress already in use") != std::string::npos)
      continue;
    ASSERT_EQ(ports, (std::vector<int>{base, base + 1, base + 2})) << serve.output();
    // serve prints the ports before it installs its signal handlers (sim/cli/cmd_serve.cpp):
    // its "Ctrl-C stops" line comes after them.
    ASSERT_FALSE(serve.wait_for(std::regex("Ctrl-C stops"), 30s).empty()) << serve.output();
    EXPECT_EQ(serve.signal_and_wait(SIGTERM), 0) << serve.output();
    return;
  }
  FAIL() << "no three consecutive free ports in five attempts";
}

}  // namespace
}  // namespace tracklab::arcos
