// Output folders and signals as a user meets them: a second run into a busy --out is refused
// with the holder's PID and the first keeps its own log; SIGHUP ends a run like Ctrl-C; a killed
// run leaves no stale lock and `plot` names its temporary log; a dead ARCOS link is not reported
// as a stopped robot; and the small faults: duplicate YAML keys, absurd profile values, a csv:
// trajectory taken from the project folder.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/cli.hpp"
#include "tests/support/command.hpp"

namespace fs = std::filesystem;
using namespace tracklab::test::cli;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

Result tl(const std::string& args, const std::string& prefix = "") {
  return tracklab::test::tracklab(args, prefix);
}

// `tracklab ARGS` as a child process; stdout and stderr to `log` (or /dev/null).
// With `ignore_hup` the child starts with SIGHUP ignored, as under nohup.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log = "/dev/null",
            bool ignore_hup = false) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (ignore_hup) signal(SIGHUP, SIG_IGN);  // an ignored signal stays ignored across exec
    const int out = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, 1);
    dup2(out, 2);
    std::vector<char*> argv{const_cast<char*>(TRACKLAB_EXE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(TRACKLAB_EXE, argv.data());
    _exit(127);
  }
  return pid;
}

int exit_code(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

// The process doing `run`'s work: the child the started process waits for (sim/cli/exit_guard).
pid_t worker_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children");
  pid_t child = 0;
  return in >> child ? child : pid;
}

class CliOutputs : public CliTest {};

}  // namespace

// The second run into a busy --out used to truncate the first's log.csv.tmp and end
// with the other's data. Now it is refused, naming the holder, and the first keeps its own.
TEST_F(CliOutputs, SecondRunIntoABusyFolderIsRefusedAndTheFirstKeepsItsLog) {
  const fs::path out = dir_ / "X";
  const pid_t first = spawn({"run", "--controller", "lacr", "--trajectory", "square", "--duration",
                             "100000", "--no-plots", "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return logging(out); }));
  const pid_t worker = worker_of(first);  // the lock's holder
  const Result second =
      tl("run --controller pi --trajectory circle --duration 5 --no-plots "
         "--out " +
         out.string());
  kill(first, SIGINT);
  EXPECT_EQ(exit_code(first), 130);
  EXPECT_EQ(second.rc, 1) << second.output;
  EXPECT_NE(second.output.find(out.string() + ": in use by another tracklab process (pid " +
                               std::to_string(worker) + ")"),
            std::string::npos)
      << second.output;
  // The folder holds the first run's outputs only: lacr on the square, not pi on the circle.
  EXPECT_NE(slurp(out / "run.yaml").find("name: lacr"), std::string::npos);
  EXPECT_NE(slurp(out / "run.yaml").find("name: square"), std::string::npos);
  const std::string log = slurp(out / "log.csv");
  EXPECT_GT(std::count(log.begin(), log.end(), '\n'), 2);
  EXPECT_TRUE(temp_log(out).empty());
  EXPECT_FALSE(fs::exists(out / ".tracklab.lock"));
}

// SIGHUP (a closed terminal) killed the run with 129, leaving only the temporary
// log: no metrics, no stop sent. Now it ends the run as SIGINT does.
TEST_F(CliOutputs, SighupEndsTheRunLikeCtrlC) {
  const fs::path out = dir_ / "Y";
  const pid_t pid = spawn({"run", "--trajectory", "circle", "--duration", "100000", "--no-plots",
                           "--out", out.string()},
                          dir_ / "y.log");
  ASSERT_TRUE(wait_until([&] { return logging(out); }));
  kill(pid, SIGHUP);
  EXPECT_EQ(exit_code(pid), 130);
  EXPECT_NE(slurp(out / "metrics.json").find("\"interrupted\": true"), std::string::npos);
  const std::string log = slurp(out / "log.csv");
  EXPECT_GT(std::count(log.begin(), log.end(), '\n'), 2);
  EXPECT_TRUE(temp_log(out).empty());
  EXPECT_NE(slurp(dir_ / "y.log").find("the robot was stopped"), std::string::npos);
}

// Under nohup (SIGHUP ignored by the parent) the run outlives its terminal: tracklab must not
// put its own handler over the user's choice.
TEST_F(CliOutputs, UnderNohupSighupDoesNotEndTheRun) {
  const fs::path out = dir_ / "N";
  const pid_t pid = spawn({"run", "--trajectory", "circle", "--duration", "100000", "--no-plots",
                           "--out", out.string()},
                          "/dev/null", true);
  ASSERT_TRUE(wait_until([&] { return logging(out); }));
  kill(pid, SIGHUP);
  // Still logging well after the hangup: the log grows by a further 100 rows.
  const auto size = [&] {
    std::error_code ec;
    const auto n = fs::file_size(temp_log(out), ec);
    return ec ? std::uintmax_t{0} : n;
  };
  const std::uintmax_t at_hup = size();
  EXPECT_TRUE(wait_until([&] { return size() > at_hup + 100 * 80; }));
  EXPECT_EQ(waitpid(pid, nullptr, WNOHANG), 0) << "the run ended on an ignored SIGHUP";
  kill(pid, SIGINT);
  EXPECT_EQ(exit_code(pid), 130);
}

// SIGHUP in every command that runs robots: compare stops its runs and keeps what ran.
TEST_F(CliOutputs, SighupEndsACompareLikeCtrlC) {
  const fs::path out = dir_ / "C";
  const pid_t pid = spawn({"compare", "--controllers", "lacr,pi", "--duration", "100000",
                           "--no-plots", "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return logging(out / "lacr"); }));
  kill(pid, SIGHUP);
  EXPECT_EQ(exit_code(pid), 130);
  EXPECT_NE(slurp(out / "pi" / "metrics.json").find("\"interrupted\": true"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "ise.csv"));
}

// A SIGKILL'd run (the process doing its work): the kernel drops its lock, so the next run may
// use the folder; `plot` says the log is under its temporary name instead of "cannot open". The
// started process ends by the same signal.
TEST_F(CliOutputs, KilledRunLeavesNoStaleLockAndPlotNamesItsTemporaryLog) {
  const fs::path out = dir_ / "K";
  const pid_t pid = spawn({"run", "--duration", "100000", "--no-plots", "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return logging(out); }));
  kill(worker_of(pid), SIGKILL);
  EXPECT_EQ(exit_code(pid), -SIGKILL);
  const fs::path temp = temp_log(out);
  ASSERT_FALSE(temp.empty());
  const Result plot = tl("plot " + out.string());
  EXPECT_EQ(plot.rc, 1);
  EXPECT_NE(plot.output.find("the run did not end"), std::string::npos) << plot.output;
  EXPECT_NE(plot.output.find(temp.string()), std::string::npos) << plot.output;
  const Result again = tl("run --duration 2 --no-plots --out " + out.string());
  EXPECT_EQ(again.rc, 0) << again.output;
}

// The started process killed with -9 (a test's timeout, an impatient user): the process doing
// the work is told with SIGTERM and ends the run as SIGTERM does, the log and metrics kept,
// instead of running on unwatched.
TEST_F(CliOutputs, KillingTheStartedProcessEndsTheRunAsSigtermDoes) {
  const fs::path out = dir_ / "P";
  const pid_t pid = spawn({"run", "--duration", "100000", "--no-plots", "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return logging(out); }));
  ASSERT_NE(worker_of(pid), pid);
  kill(pid, SIGKILL);
  EXPECT_EQ(exit_code(pid), -SIGKILL);
  ASSERT_TRUE(wait_until([&] { return fs::exists(out / "metrics.json"); }, 10s));
  EXPECT_NE(slurp(out / "metrics.json").find("\"interrupted\": true"), std::string::npos);
}

// Over a dead link the stop cannot reach the robot: the run must not say it was stopped.
TEST_F(CliOutputs, DeadArcosLinkSaysTheStopCouldNotBeSent) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t serve = fork();
  if (serve == 0) {
    dup2(fds[1], 2);
    close(fds[0]);
    close(fds[1]);
    execl(TRACKLAB_EXE, TRACKLAB_EXE, "serve", "--listen", "127.0.0.1:0", "--duration", "600",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  std::string err, port;
  const std::regex listening("listening on 127\\.0\\.0\\.1:(\\d+)");
  const auto end = Clock::now() + 30s;
  while (port.empty() && Clock::now() < end) {
    pollfd p{fds[0], POLLIN, 0};
    if (poll(&p, 1, 100) <= 0) continue;
    char buf[512];
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n <= 0) break;
    err.append(buf, static_cast<std::size_t>(n));
    std::smatch m;
    if (std::regex_search(err, m, listening)) port = m[1];
  }
  ASSERT_FALSE(port.empty()) << err;
  const fs::path out = dir_ / "A";
  const pid_t run = spawn({"run", "--backend", "arcos", "--connect", "127.0.0.1:" + port,
                           "--duration", "600", "--no-plots", "--out", out.string()},
                          dir_ / "a.log");
  // The temporary log exists once the handshake is done and the loop starts (its rows are
  // buffered, so at real-time pace it stays empty for a while).
  const bool started = wait_until([&] { return !temp_log(out).empty(); });
  kill(serve, SIGKILL);  // the link dies with the robot's end of it
  waitpid(serve, nullptr, 0);
  close(fds[0]);
  ASSERT_TRUE(started) << slurp(dir_ / "a.log");
  EXPECT_EQ(exit_code(run), 1);
  const std::string said = slurp(dir_ / "a.log");
  EXPECT_NE(said.find("the stop could not be sent"), std::string::npos) << said;
  EXPECT_EQ(said.find("the robot was stopped"), std::string::npos) << said;
  EXPECT_TRUE(fs::exists(out / "log.csv")) << "the log up to the loss is kept";
}

TEST_F(CliOutputs, DuplicateScenarioKeyIsRefusedNamingBothLines) {
  const fs::path s = dir_ / "dup.yaml";
  std::ofstream(s) << "controller:\n  name: lacr\n  k_x: 0.5\nT: 0.1\ncontroller:\n  k_y: 1\n";
  const Result r =
      tl("run --config " + s.string() + " --duration 1 --no-plots --out " + (dir_ / "o").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find(s.string() + ":5: controller: duplicate key (first at line 1)"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "o"));
}

TEST_F(CliOutputs, DuplicateParamsFileKeyIsRefused) {
  const fs::path p = dir_ / "tuned.yaml";
  std::ofstream(p) << "controller:\n  name: lacr\n  k_x: 0.5\n  k_x: 0.9\n";
  const Result r =
      tl("run --params " + p.string() + " --duration 1 --no-plots --out " + (dir_ / "o").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find(p.string() + ":4: controller.k_x: duplicate key (first at line 3)"),
            std::string::npos)
      << r.output;
}

TEST_F(CliOutputs, AbsurdProfileOverrideIsRefusedWithItsRange) {
  const Result r =
      tl("run --set robot.firmware.encoder_ticks_per_rev=1e30 --duration 1 --no-plots --out " +
         (dir_ / "o").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("firmware.encoder_ticks_per_rev"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[1, 1e+08] ticks/rev, got 1e+30"), std::string::npos) << r.output;
}

// A relative csv: path missing beside the scenario is not quietly taken from the project's data
// folder (here a data folder that has one of that name); the error says where it looked.
TEST_F(CliOutputs, CsvTrajectoryIsNotTakenFromTheProjectFolder) {
  const fs::path data = dir_ / "data";
  fs::create_directories(data);
  fs::create_directory_symlink(fs::path(TRACKLAB_SOURCE_DIR) / "robots", data / "robots");
  std::ofstream(data / "path.csv") << "t,x,y\n0,0,0\n10,1,0\n";
  fs::create_directories(dir_ / "worlds");
  const fs::path s = dir_ / "worlds" / "s.yaml";
  std::ofstream(s) << "trajectory:\n  name: csv:path.csv\n";
  const Result r = tl("run --config " + s.string() + " --no-plots --out " + (dir_ / "o").string(),
                      "TRACKLAB_DATA_PATH=" + data.string() + " ");
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("file not found: 'path.csv' (looked for " +
                          (dir_ / "worlds" / "path.csv").string() + ")"),
            std::string::npos)
      << r.output;
}
