// `tracklab sweep` as a user runs it: the outputs and the printed summary, a sweep.yaml that
// repeats the sweep bit for bit, SIGKILL then --resume, Ctrl-C, every class of bad spec refused
// before anything runs, and (when MPI is built) mpirun ranks giving the threaded runs.csv.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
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

std::size_t lines(const fs::path& f) {
  const std::string s = slurp(f);
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

// Starts the command in its own process (no shell), output to `log`; returns its pid.
pid_t spawn(const std::string& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd =
        std::string("exec ") + TRACKLAB_EXE + " " + args + " >" + log.string() + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Waits until `file` has at least `n` lines (a header and n - 1 rows) or 60 s pass.
bool wait_lines(const fs::path& file, std::size_t n) {
  for (int i = 0; i < 6000; ++i) {
    if (fs::exists(file) && lines(file) >= n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

class CliSweep : public ::testing::Test {
 protected:
  std::string world(const char* name) const {
    return (fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / name).string();
  }
  // 2 controllers x 3 gains x 2 floors = 12 runs of 4 s.
  std::string base(int samples = 2) const {
    return "sweep --config " + world("paper-square.yaml") +
           " --controllers lacr,pi --grid controller.k_x=0.8:0.9:3"
           " --random 'world.floor_friction=uniform(0.6,1)' --samples " +
           std::to_string(samples) + " --set duration=4";
  }
  TempDir tmp_{"tracklab_cli_sweep"};
  fs::path dir_ = tmp_.path();
};

TEST_F(CliSweep, WritesItsOutputsAndSweepYamlRepeatsItBitForBit) {
  const Result r = tracklab(base() + " --jobs 2 --out " + (dir_ / "a").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  for (const char* f :
       {"runs.csv", "summary.csv", "sweep.yaml", "distribution.png", "distribution.svg"})
    EXPECT_TRUE(fs::exists(dir_ / "a" / f)) << f;
  EXPECT_EQ(lines(dir_ / "a" / "runs.csv"), 13u);
  EXPECT_NE(r.output.find("lacr: 6 runs, 0 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pi: 6 runs, 0 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ise.truth.e_x"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("all 12 runs complete"), std::string::npos) << r.output;
  // The default keep is "failed": no run failed, so no run folder.
  EXPECT_TRUE(!fs::exists(dir_ / "a" / "runs") || fs::is_empty(dir_ / "a" / "runs"));

  const Result again = tracklab("sweep --spec " + (dir_ / "a" / "sweep.yaml").string() +
                                " --jobs 1 --no-plots --out " + (dir_ / "b").string());
  ASSERT_EQ(again.rc, 0) << again.output;
  EXPECT_EQ(slurp(dir_ / "b" / "runs.csv"), slurp(dir_ / "a" / "runs.csv"));
  EXPECT_EQ(slurp(dir_ / "b" / "sweep.yaml"), slurp(dir_ / "a" / "sweep.yaml"));
  EXPECT_FALSE(fs::exists(dir_ / "b" / "distribution.png"));
}

TEST_F(CliSweep, ParamsFileGivesTheSameRunsAsTheSameSetAndBelongsToOneController) {
  std::ofstream(dir_ / "tuned.yaml") << "controller.name: lacr\ncontroller.k_x: 0.5\n";
  const std::string grid = "sweep --config " + world("paper-square.yaml") +
                           " --grid controller.k4=0.4,0.5 --set duration=4 --no-plots";
  const Result p = tracklab(grid + " --params " + (dir_ / "tuned.yaml").string() + " --out " +
                            (dir_ / "p").string());
  ASSERT_EQ(p.rc, 0) << p.output;
  const Result s = tracklab(grid + " --controllers lacr --set controller.k_x=0.5 --out " +
                            (dir_ / "s").string());
  ASSERT_EQ(s.rc, 0) << s.output;
  EXPECT_EQ(slurp(dir_ / "p" / "runs.csv"), slurp(dir_ / "s" / "runs.csv"));
  // ... and k_x = 0.5 is not the default 0.9: the file really changed the runs.
  const Result d = tracklab(grid + " --controllers lacr --out " + (dir_ / "d").string());
  ASSERT_EQ(d.rc, 0) << d.output;
  EXPECT_NE(slurp(dir_ / "d" / "runs.csv"), slurp(dir_ / "s" / "runs.csv"));

  const Result two = tracklab(grid + " --controllers lacr,pi --params " +
                              (dir_ / "tuned.yaml").string() + " --out " + (dir_ / "t").string());
  EXPECT_EQ(two.rc, 1) << two.output;
  EXPECT_NE(two.output.find("sweep it alone"), std::string::npos) << two.output;
  const Result other = tracklab(grid + " --controllers pi --params " +
                                (dir_ / "tuned.yaml").string() + " --out " + (dir_ / "o").string());
  EXPECT_EQ(other.rc, 1) << other.output;
  EXPECT_FALSE(fs::exists(dir_ / "t" / "runs.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "o" / "runs.csv"));
}

TEST_F(CliSweep, AGainGridDrawsAHeatMap) {
  const Result r = tracklab("sweep --config " + world("paper-square.yaml") +
                            " --grid controller.k3=0.6,0.8 --grid controller.k4=0.3:0.5:2"
                            " --set duration=4 --out " +
                            (dir_ / "g").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "g" / "heatmap-lacr.png")) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "g" / "heatmap-lacr.svg"));
  EXPECT_FALSE(fs::exists(dir_ / "g" / "distribution.png"));  // one run per point
  EXPECT_NE(r.output.find("lacr: 4 runs"), std::string::npos) << r.output;
}

TEST_F(CliSweep, AKilledSweepResumesRunningOnlyTheMissingRuns) {
  const fs::path whole = dir_ / "whole", cut = dir_ / "cut";
  ASSERT_EQ(tracklab(base() + " --jobs 2 --no-plots --out " + whole.string()).rc, 0);

  const pid_t pid = spawn(base() + " --jobs 1 --no-plots --out " + cut.string(), dir_ / "log");
  ASSERT_TRUE(wait_lines(cut / "runs.csv.partial", 1 + 3)) << slurp(dir_ / "log");
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::size_t kept = lines(cut / "runs.csv.partial") - 1;  // whole rows: fsynced one by one
  ASSERT_LT(kept, 12u) << "the sweep ended before the kill";

  const Result r = tracklab(base() + " --jobs 2 --no-plots --resume --out " + cut.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("resuming: " + std::to_string(kept) + " of 12 runs done, " +
                          std::to_string(12 - kept) + " to run"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(slurp(cut / "runs.csv"), slurp(whole / "runs.csv"));
  EXPECT_FALSE(fs::exists(cut / "runs.csv.partial"));
}

TEST_F(CliSweep, CtrlCKeepsThePartialTableAndSaysHowToFinish) {
  const fs::path out = dir_ / "int";
  const pid_t pid = spawn(base(20) + " --jobs 1 --no-plots --out " + out.string(), dir_ / "log");
  ASSERT_TRUE(wait_lines(out / "runs.csv.partial", 1 + 2)) << slurp(dir_ / "log");
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << slurp(dir_ / "log");
  EXPECT_NE(slurp(dir_ / "log").find("--resume"), std::string::npos) << slurp(dir_ / "log");
  EXPECT_TRUE(fs::exists(out / "runs.csv.partial"));
  EXPECT_FALSE(fs::exists(out / "runs.csv"));
  // Without --resume the folder is not overwritten.
  const Result r = tracklab(base(20) + " --out " + out.string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("already holds a sweep"), std::string::npos) << r.output;
}

TEST_F(CliSweep, BadSpecsAreRefusedBeforeAnythingRuns) {
  struct Case {
    std::string flags, message;
  };
  const std::string cfg = " --config " + world("paper-square.yaml") + " --set duration=4";
  const Case cases[] = {
      {cfg + " --grid wrold.floor_friction=0.5,0.6", "wrold"},
      {cfg + " --grid controller.k_q=0.1,0.2", "k_q"},
      {cfg + " --grid controller.k3=0.9:0.5:3", "reversed range"},
      {cfg + " --grid controller.k3=0.5:0.9:0", "N = 0"},
      {cfg + " --random 'controller.k3=gamma(1,2)'", "unknown distribution 'gamma'"},
      {cfg + " --random 'controller.k3=normal(0.5,-0.1)'", "sigma must be > 0"},
      {cfg + " --grid controller.k3=0.5,1.2", "k3"},
      {cfg + " --samples 0 --random 'controller.k3=uniform(0.2,0.4)'", "samples"},
  };
  for (const Case& c : cases) {
    const fs::path out = dir_ / "never";
    const Result r = tracklab("sweep" + c.flags + " --out " + out.string());
    EXPECT_EQ(r.rc, 1) << c.flags << "\n" << r.output;
    EXPECT_NE(r.output.find("tracklab: error:"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.flags << "\n" << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.flags;
  }
  // A spec file names its line.
  std::ofstream(dir_ / "bad.yaml") << "config: " << world("paper-square.yaml")
                                   << "\ngrid:\n  controller.k3: \"0.5:0.9:5\"\nsampels: 3\n";
  const Result r = tracklab("sweep --spec " + (dir_ / "bad.yaml").string() + " --out " +
                            (dir_ / "never").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("bad.yaml:4: sampels"), std::string::npos) << r.output;
}

TEST_F(CliSweep, AFailedRunIsARowAndTheSweepStillSucceeds) {
  const std::string plugin =
      std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_faulty.so";
  const Result r =
      tracklab("sweep --config " + world("paper-square.yaml") + " --controllers " + plugin +
               " --grid controller.mode=ok,throw --set duration=4"
               " --set controller.x=0.3 --out " +
               (dir_ / "f").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("1 of 2 runs failed"), std::string::npos) << r.output;
  const std::string csv = slurp(dir_ / "f" / "runs.csv");
  EXPECT_NE(csv.find(",throw,failed,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("compute exploded"), std::string::npos) << csv;
  EXPECT_TRUE(fs::exists(dir_ / "f" / "runs" / "1" / "log.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "f" / "runs" / "0"));
}

#ifdef TRACKLAB_MPIEXEC
TEST_F(CliSweep, MpiRanksGiveTheThreadedRunsCsv) {
  ASSERT_EQ(tracklab(base() + " --jobs 2 --no-plots --out " + (dir_ / "threads").string()).rc, 0);
  // Three ranks of one thread each; rank 0 also runs points. As root Open MPI needs consent.
  const std::string mpirun =
      std::string(TRACKLAB_MPIEXEC) + " --allow-run-as-root --oversubscribe -n 3 ";
  const Result r = tracklab(base() + " --jobs 1 --no-plots --out " + (dir_ / "mpi").string(),
                            "OMPI_MCA_rmaps_base_oversubscribe=1 " + mpirun);
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "mpi" / "runs.csv"), slurp(dir_ / "threads" / "runs.csv"));
  EXPECT_NE(r.output.find("all 12 runs complete"), std::string::npos) << r.output;
  // A bad spec under mpirun: every rank ends, rank 0 with the error.
  const Result bad =
      tracklab("sweep --config " + world("paper-square.yaml") +
                   " --grid controller.k3=0.5,1.2 --out " + (dir_ / "never").string(),
               mpirun);
  EXPECT_NE(bad.rc, 0);
  EXPECT_NE(bad.output.find("k3"), std::string::npos) << bad.output;
}
#endif

}  // namespace
