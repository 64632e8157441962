// What no input may do to the command: a YAML file that expands without end (every reader of a
// file refuses it, naming it, at once), a controller that never returns from compute() (Ctrl-C
// and SIGTERM still end the process, with a robot over ARCOS commanded to stop first).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "sim/core/yaml_keys.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "tests/hardware/arcos_raw_client.hpp"
#include "tests/hardware/served_ramp.hpp"
#include "tests/support/cli.hpp"
#include "tests/support/process.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/wait.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using tracklab::test::Process;
using tracklab::test::Result;
using tracklab::test::TempDir;
using tracklab::test::wait_until;
using Clock = std::chrono::steady_clock;

namespace {

const std::string kFaulty =
    std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_faulty.so";

// Ten levels of ten aliases: 600 bytes, 10^10 nodes expanded.
void write_alias_bomb(const fs::path& file) {
  std::ofstream out(file);
  out << "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 10; ++i) {
    out << "a" << i << ": &a" << i << " [";
    for (int k = 0; k < 10; ++k) out << (k ? ", " : "") << "*a" << i - 1;
    out << "]\n";
  }
}

struct Reader {
  const char* what;
  std::string args;  // FILE stands for the bomb
};

class AliasBomb : public ::testing::TestWithParam<Reader> {};

// Every file the command reads goes through the one loader: refused at once, naming the file,
// well inside the test's 60 s limit (a reader walking the expanded aliases takes many minutes).
TEST_P(AliasBomb, IsRefusedNamingTheFile) {
  const TempDir tmp("tracklab_reliab_yaml");
  const fs::path bomb = tmp / "bomb.yaml";
  write_alias_bomb(bomb);
  std::string args = GetParam().args;
  for (std::size_t at; (at = args.find("FILE")) != std::string::npos;)
    args.replace(at, 4, bomb.string());
  for (std::size_t at; (at = args.find("OUT")) != std::string::npos;)
    args.replace(at, 3, (tmp / "out").string());
  const Result r = tracklab::test::tracklab(args, "timeout -s KILL 60 ");
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.rc, -1) << "killed: " << r.output;
  EXPECT_NE(r.output.find(bomb.string() + ": the document expands to more than " +
                          std::to_string(tracklab::kYamlMaxNodes) + " nodes"),
            std::string::npos)
      << r.output;
}

INSTANTIATE_TEST_SUITE_P(
    Readers, AliasBomb,
    ::testing::Values(Reader{"scenario", "run --config FILE --no-plots --out OUT"},
                      Reader{"params", "run --params FILE --no-plots --out OUT"},
                      Reader{"models", "run --models FILE --duration 1 --no-plots --out OUT"},
                      Reader{"profile", "run --set robot.profile=FILE --no-plots --out OUT"},
                      Reader{"spec", "sweep --spec FILE --out OUT"},
                      Reader{"world", "serve --world FILE --listen 127.0.0.1:0 --duration 1"}),
    [](const auto& info) { return std::string(info.param.what); });

// A YAML over the size limit is refused by its size, before it is read: a sparse gigabyte.
TEST(CliReliability, HugeYamlIsRefusedByItsSize) {
  const TempDir tmp("tracklab_reliab_yaml");
  const fs::path big = tmp / "big.yaml";
  { std::ofstream(big) << "duration: 5\n"; }
  fs::resize_file(big, std::uintmax_t{1} << 30);
  const Result r = tracklab::test::tracklab(
      "run --config " + big.string() + " --no-plots --out " + (tmp / "out").string(),
      "timeout -s KILL 60 ");
  EXPECT_NE(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find(big.string() + ": 1073741824 bytes, over the limit of " +
                          std::to_string(tracklab::kYamlMaxBytes) + " bytes"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(tmp / "out" / "log.csv"));
}

class StuckController : public ::testing::TestWithParam<std::pair<const char*, int>> {};

// A controller stuck in compute() on the simulated robot: the signal ends the process with the
// interrupt's code, in about the 0.5 s grace, and says where the rows logged so far are.
TEST_P(StuckController, SignalEndsTheSimulatedRun) {
  const auto [mode, sig] = GetParam();
  const TempDir tmp("tracklab_reliab_stuck");
  const fs::path out = tmp / "run";
  Process run({TRACKLAB_EXE, "run", "--backend", "model", "--controller", kFaulty, "--set",
               std::string("controller.mode=") + mode, "--set", "controller.x=0.2", "--duration",
               "100", "--no-plots", "--out", out.string()});
  ASSERT_FALSE(run.wait_for(std::regex("faulty: stuck in compute"), 60s).empty()) << run.output();
  const auto sent = Clock::now();
  const int rc = run.signal_and_wait(sig, 10s);
  const double took = std::chrono::duration<double>(Clock::now() - sent).count();
  EXPECT_FALSE(run.killed_by_signal()) << run.output();
  EXPECT_EQ(rc, 130) << run.output();
  std::printf("signal to exit: %.3f s\n", took);
  EXPECT_NE(run.output().find("run interrupted inside the controller"), std::string::npos)
      << run.output();
  EXPECT_FALSE(fs::exists(out / "metrics.json")) << "no metrics claimed for a cut-short run";
}

// compare and reproduce run controllers as run does: Ctrl-C inside one that never returns ends
// the command in about the 0.5 s grace, with the interrupt's code.
TEST(CliReliability, StuckControllerInACompareEndsOnSigint) {
  const TempDir tmp("tracklab_reliab_stuck");
  Process compare({TRACKLAB_EXE, "compare", "--controllers", kFaulty, "--set", "backend=model",
                   "--set", "controller.mode=block", "--set", "controller.x=0.2", "--duration",
                   "100", "--no-plots", "--out", (tmp / "c").string()});
  ASSERT_FALSE(compare.wait_for(std::regex("faulty: stuck in compute"), 60s).empty())
      << compare.output();
  const auto sent = Clock::now();
  EXPECT_EQ(compare.signal_and_wait(SIGINT, 10s), 130) << compare.output();
  const double took = std::chrono::duration<double>(Clock::now() - sent).count();
  std::printf("signal to exit: %.3f s\n", took);
  EXPECT_LT(took, 5.0);
  EXPECT_NE(compare.output().find("compare interrupted inside a controller"), std::string::npos)
      << compare.output();
}

INSTANTIATE_TEST_SUITE_P(Modes, StuckController,
                         ::testing::Values(std::pair{"spin", SIGINT}, std::pair{"block", SIGTERM}),
                         [](const auto& info) {
                           return std::string(info.param.first) +
                                  (info.param.second == SIGINT ? "_SIGINT" : "_SIGTERM");
                         });

using tracklab::arcos::testing::ServedRamp;

// Over ARCOS the robot outlives the process: the watcher thread sends the stop (VEL 0, ENABLE 0,
// CLOSE) while the run loop's thread is still inside compute(), well before the firmware's own
// 2 s watchdog would.
TEST(CliReliability, StuckControllerOverArcosStopsTheRobotOnSigint) {
  ServedRamp served;
  const TempDir tmp("tracklab_reliab_stuck");
  Process run({TRACKLAB_EXE, "run", "--backend", "arcos", "--connect",
               "127.0.0.1:" + std::to_string(served.port), "--controller", kFaulty, "--set",
               "controller.mode=block", "--set", "controller.x=0.2", "--trajectory", "line",
               "--duration", "100", "--no-plots", "--out", (tmp / "run").string()});
  ASSERT_FALSE(run.wait_for(std::regex("faulty: stuck in compute"), 60s).empty()) << run.output();
  ASSERT_GT(served.robot.target().v, 0.1) << "the robot drives on the last command";
  const int rc = run.signal_and_wait(SIGINT, 10s);
  EXPECT_EQ(rc, 130) << run.output();
  EXPECT_TRUE(wait_until([&] { return served.logged("client sent CLOSE"); }, 5s));
  EXPECT_EQ(served.robot.target().v, 0);
  EXPECT_FALSE(served.robot.enabled());
  EXPECT_NE(run.output().find("the robot was stopped"), std::string::npos) << run.output();
}

// runs.csv's rows, header first.
std::vector<std::string> rows(const fs::path& csv) {
  std::vector<std::string> out;
  std::ifstream in(csv);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// A sweep over the faulty plugin's modes: the well-behaved run is complete, and each run that
// kills its process (a segfault, _exit(0), abort) is that run's failed row, naming what happened,
// and the sweep goes on to write runs.csv.
class CrashingRuns : public ::testing::Test {
 protected:
  Result sweep(const std::string& modes, const std::string& more, const fs::path& out) {
    return tracklab::test::tracklab("sweep --config " + tracklab::test::world("paper-square.yaml") +
                                        " --controllers " + kFaulty +
                                        " --grid controller.mode=" + modes +
                                        " --set controller.x=0.2 --set duration=1 --no-plots " +
                                        more + " --out " + out.string(),
                                    // Under AddressSanitizer a segfault is ASan's report and exit
                                    // code 1; handle_segv=0 leaves it the signal a user's build
                                    // sees (other builds ignore ASAN_OPTIONS).
                                    "ASAN_OPTIONS=handle_segv=0:${ASAN_OPTIONS:-} "
                                    "timeout -s KILL 120 ");
  }
  TempDir tmp_{"tracklab_reliab_sweep"};
};

TEST_F(CrashingRuns, EachIsAFailedRowNamingItsSignalOrExitCode) {
  const Result r = sweep("ok,segv,exit0,abort", "--jobs 2", tmp_ / "a");
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::vector<std::string> a = rows(tmp_ / "a" / "runs.csv");
  ASSERT_EQ(a.size(), 5u) << r.output;
  EXPECT_NE(a[1].find(",complete,"), std::string::npos) << a[1];
  EXPECT_NE(a[2].find("killed by signal 11 (SIGSEGV"), std::string::npos) << a[2];
  EXPECT_NE(a[3].find("exited with code 0 before reporting its result"), std::string::npos) << a[3];
  EXPECT_NE(a[4].find("killed by signal 6 (SIGABRT"), std::string::npos) << a[4];
  EXPECT_NE(r.output.find("3 of 4 runs failed"), std::string::npos) << r.output;
  // The same rows whatever the number of workers.
  const Result one = sweep("ok,segv,exit0,abort", "--jobs 1", tmp_ / "b");
  ASSERT_EQ(one.rc, 0) << one.output;
  EXPECT_EQ(tracklab::test::slurp(tmp_ / "b" / "runs.csv"),
            tracklab::test::slurp(tmp_ / "a" / "runs.csv"));
}

// --run-timeout: a run that never returns is killed at its limit and is a failed row; the
// sweep goes on to the others.
TEST_F(CrashingRuns, ARunPastTheTimeoutIsAFailedRow) {
  const Result r = sweep("spin,ok", "--jobs 2 --run-timeout 3", tmp_ / "t");
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::vector<std::string> t = rows(tmp_ / "t" / "runs.csv");
  ASSERT_EQ(t.size(), 3u) << r.output;
  EXPECT_NE(t[1].find("timed out: the run took longer than --run-timeout 3 s"), std::string::npos)
      << t[1];
  EXPECT_NE(t[2].find(",complete,"), std::string::npos) << t[2];
}

// Ctrl-C during a sweep whose run never returns: the sweep ends at once with the interrupt's
// code and keeps what finished for --resume.
TEST_F(CrashingRuns, SigintEndsASweepWhoseRunNeverReturns) {
  const fs::path out = tmp_ / "i";
  Process sweep({TRACKLAB_EXE, "sweep", "--config", tracklab::test::world("paper-square.yaml"),
                 "--controllers", kFaulty, "--grid", "controller.mode=block", "--set",
                 "controller.x=0.2", "--set", "duration=100", "--no-plots", "--out", out.string()});
  ASSERT_FALSE(sweep.wait_for(std::regex("faulty: stuck in compute"), 60s).empty())
      << sweep.output();
  const int rc = sweep.signal_and_wait(SIGINT, 10s);
  EXPECT_FALSE(sweep.killed_by_signal()) << sweep.output();
  EXPECT_EQ(rc, 130) << sweep.output();
  EXPECT_NE(sweep.output().find("sweep interrupted"), std::string::npos) << sweep.output();
}

// --resume takes a row only when it was run from the point it claims: each row carries the
// fingerprint of its resolved point (scenario content, plugin, seed).
class ResumeFingerprint : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string robots = std::string(TRACKLAB_SOURCE_DIR) + "/robots/pioneer3dx/";
    std::ofstream(config_) << "robot:\n  urdf: " << robots
                           << "pioneer3dx.urdf\n  profile: " << robots
                           << "profile.yaml\ntrajectory:\n  name: square\n  size: 4.0\n"
                              "  speed: 0.3\ncontroller:\n  name: pi\nT: 0.1\n";
    ASSERT_EQ(sweep("").rc, 0);
    lines_ = rows(out_ / "runs.csv");
    ASSERT_EQ(lines_.size(), 5u);
  }
  Result sweep(const std::string& more) {
    return tracklab::test::tracklab("sweep --config " + config_.string() +
                                        " --controllers pi --grid controller.k_x=0.5,0.6,0.7,0.8"
                                        " --set duration=1 --no-plots --jobs 2 --out " +
                                        out_.string() + " " + more,
                                    "timeout -s KILL 120 ");
  }
  // runs.csv.partial from these lines (header first), runs.csv gone: a sweep cut short.
  void cut(const std::vector<std::string>& keep) {
    fs::remove(out_ / "runs.csv");
    fs::remove(out_ / "summary.csv");
    std::ofstream out(out_ / "runs.csv.partial");
    for (const std::string& l : keep) out << l << "\n";
  }
  static std::string with_index(std::string line, int index) {
    return std::to_string(index) + line.substr(line.find(','));
  }
  TempDir tmp_{"tracklab_reliab_resume"};
  fs::path config_ = tmp_ / "square.yaml", out_ = tmp_ / "s";
  std::vector<std::string> lines_;
};

TEST_F(ResumeFingerprint, AnUntouchedCutResumesToTheSameRows) {
  const std::string whole = tracklab::test::slurp(out_ / "runs.csv");
  cut({lines_[0], lines_[1], lines_[3]});
  const Result r = sweep("--resume");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(tracklab::test::slurp(out_ / "runs.csv"), whole);
}

// Run 2's row relabelled as run 1 (missing): its fingerprint is run 2's, so it is refused.
TEST_F(ResumeFingerprint, ARelabelledRowIsRefusedBeforeAnythingRuns) {
  cut({lines_[0], with_index(lines_[3], 0), lines_[3]});
  const std::string before = tracklab::test::slurp(out_ / "runs.csv.partial");
  const Result r = sweep("--resume");
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("run 0 was run from another point"), std::string::npos) << r.output;
  EXPECT_EQ(tracklab::test::slurp(out_ / "runs.csv.partial"), before) << "nothing ran";
}

TEST_F(ResumeFingerprint, AnUnknownIndexIsRefusedBeforeAnythingRuns) {
  cut({lines_[0], lines_[1], with_index(lines_[2], 99)});
  const std::string before = tracklab::test::slurp(out_ / "runs.csv.partial");
  const Result r = sweep("--resume");
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("run 99 is not a run of this sweep"), std::string::npos) << r.output;
  EXPECT_EQ(tracklab::test::slurp(out_ / "runs.csv.partial"), before) << "nothing ran";
}

// The scenario file edited between the cut and the resume: its rows would mix two experiments.
TEST_F(ResumeFingerprint, AnEditedScenarioIsRefused) {
  cut({lines_[0], lines_[1], lines_[2]});
  { std::ofstream(config_, std::ios::app) << "initial_offset:\n  x: 0.05\n"; }
  const Result r = sweep("--resume");
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("was run from another point"), std::string::npos) << r.output;
}

// A full disk, as a small tmpfs mounted in a user and mount namespace of its own (`unshare -rm`,
// no privileges needed): `script` runs there with DISK standing for the mount point; what it
// prints is returned (a script echoes its own "rc=$?"). Empty optional when the machine allows no
// such namespace.
std::optional<Result> on_small_disk(const fs::path& disk, const std::string& size,
                                    std::string script) {
  for (std::size_t at; (at = script.find("DISK")) != std::string::npos;)
    script.replace(at, 4, disk.string());
  fs::create_directories(disk);
  const std::string mount = "mount -t tmpfs -o size=" + size + " tmpfs " + disk.string();
  if (tracklab::test::run_command("unshare", "-rm sh -c '" + mount + "'").rc != 0)
    return std::nullopt;
  return tracklab::test::run_command("unshare", "-rm sh -c '" + mount + " && " + script + "'");
}

// log.csv cannot be written: the run still says how it went (its metrics), exits non-zero, and
// keeps the temporary with the rows that reached the disk, naming it, rather than deleting it.
TEST(CliReliability, DiskFullDuringARunKeepsTheLogTemporaryAndPrintsTheMetrics) {
  const TempDir tmp("tracklab_reliab_disk");
  const auto r = on_small_disk(
      tmp / "disk", "64k",
      std::string(TRACKLAB_EXE) +
          " run --backend model --controller pi --trajectory circle --duration 100 --no-plots "
          "--out DISK/out 2>&1; echo rc=$?; ls DISK/out");
  if (!r) GTEST_SKIP() << "no user namespace with a tmpfs here";
  EXPECT_NE(r->output.find("rc=1"), std::string::npos) << r->output;
  EXPECT_TRUE(std::regex_search(r->output, std::regex("pi on circle: [0-9]+ periods, ISE")))
      << r->output;
  EXPECT_NE(r->output.find("No space left on device"), std::string::npos) << r->output;
  const std::regex kept("kept in " + (tmp / "disk" / "out").string() +
                        "/(log\\.csv\\.[0-9]+-[0-9]+\\.tmp)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r->output, m, kept)) << r->output;
  EXPECT_NE(r->output.find("\n" + m[1].str() + "\n"), std::string::npos)
      << "the temporary is still there:\n"
      << r->output;
}

// A sweep whose run folders fill the disk stops with the error named and a non-zero exit,
// instead of counting every run as failed and exiting 0; runs.csv.partial has no row for them.
TEST(CliReliability, DiskFullDuringASweepStopsItWithTheError) {
  const TempDir tmp("tracklab_reliab_disk");
  const auto r = on_small_disk(
      tmp / "disk", "96k",
      std::string(TRACKLAB_EXE) + " sweep --config " + tracklab::test::world("paper-square.yaml") +
          " --controllers pi --grid controller.k_x=0.5,0.6,0.7 --set duration=60 --keep all"
          " --no-plots --jobs 1 --out DISK/s 2>&1; echo rc=$?; cat DISK/s/runs.csv.partial");
  if (!r) GTEST_SKIP() << "no user namespace with a tmpfs here";
  EXPECT_NE(r->output.find("rc=1"), std::string::npos) << r->output;
  EXPECT_NE(r->output.find("its outputs could not be written"), std::string::npos) << r->output;
  EXPECT_NE(r->output.find("No space left on device"), std::string::npos) << r->output;
  EXPECT_EQ(r->output.find(",failed,"), std::string::npos) << "no failed row:\n" << r->output;
}

// A video cut short by a full disk is not left under its final name, unplayable: it is written
// to a temporary, renamed only once whole, and the temporary goes with the failure.
TEST(CliReliability, DiskFullDuringAVideoLeavesNoVideo) {
  const TempDir tmp("tracklab_reliab_disk");
  const auto r = on_small_disk(tmp / "disk", "24k",
                               std::string(TRACKLAB_EXE) +
                                   " run --controller pi --trajectory circle --duration 20 "
                                   "--resolution 160x120 --fps 10 --no-plots --out " +
                                   (tmp / "out").string() +
                                   " --video DISK/v.mp4 2>&1; echo rc=$?; ls -a DISK");
  if (!r) GTEST_SKIP() << "no user namespace with a tmpfs here";
  EXPECT_EQ(r->output.find("rc=0"), std::string::npos) << r->output;
  EXPECT_EQ(r->output.find("\nv.mp4\n"), std::string::npos) << "a cut-short video:\n" << r->output;
  EXPECT_EQ(r->output.find(".tmp\n"), std::string::npos) << r->output;
}

// Figures that do not fit on the disk (PLplot reports no failed write: it leaves a 0-byte or cut
// PNG) are an error naming the figure, with no figure left under its name and no temporary:
// the run's figures after its log, and a sweep's heat map.
TEST(CliReliability, DiskFullWhileWritingFiguresIsAnError) {
  const TempDir tmp("tracklab_reliab_disk");
  const auto r = on_small_disk(
      tmp / "disk", "48k",
      std::string(TRACKLAB_EXE) +
          " run --backend model --controller pi --trajectory circle --duration 2 --out DISK/run"
          " 2>&1; echo rc=$?; ls -a DISK/run; " +
          TRACKLAB_EXE + " sweep --config " + tracklab::test::world("paper-square.yaml") +
          " --controllers pi --grid controller.k_x=0.5,0.6 --grid controller.k_y=0.5,0.6"
          " --set duration=0.5 --jobs 1 --out DISK/sweep 2>&1; echo rc=$?;"
          " ls -a DISK/sweep");
  if (!r) GTEST_SKIP() << "no user namespace with a tmpfs here";
  EXPECT_EQ(r->output.find("rc=0"), std::string::npos) << r->output;
  EXPECT_NE(r->output.find("xy.png: the figure could not be written whole"), std::string::npos)
      << r->output;
  EXPECT_NE(r->output.find("heatmap-pi.png: the figure could not be written whole"),
            std::string::npos)
      << r->output;
  EXPECT_EQ(r->output.find("\nxy.png\n"), std::string::npos) << r->output;
  EXPECT_EQ(r->output.find("\nheatmap-pi.png\n"), std::string::npos) << r->output;
  EXPECT_EQ(r->output.find(".tmp\n"), std::string::npos) << r->output;
}

// Outputs go only where they were asked for, and only tracklab's own files are deleted.
class ForeignOutputs : public ::testing::Test {
 protected:
  Result run(const std::string& more) {
    return tracklab::test::tracklab(
        "run --backend model --controller pi --trajectory circle --duration 2 " + more,
        "timeout -s KILL 120 ");
  }
  TempDir tmp_{"tracklab_reliab_outputs"};
};

// --out on a link to another folder wrote into that folder (/etc as root).
TEST_F(ForeignOutputs, AnOutThatIsASymlinkIsRefused) {
  fs::create_directories(tmp_ / "elsewhere");
  fs::create_directory_symlink(tmp_ / "elsewhere", tmp_ / "link");
  for (const std::string& out : {(tmp_ / "link").string(), (tmp_ / "link").string() + "/"}) {
    const Result r = run("--no-plots --out " + out);
    EXPECT_EQ(r.rc, 1) << r.output;
    EXPECT_NE(r.output.find("the output folder is a symbolic link"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::is_empty(tmp_ / "elsewhere"));
  }
}

// A rerun removes the figures tracklab drew there before, and no others: the user's own xy.png
// was deleted by any rerun.
TEST_F(ForeignOutputs, ARerunDeletesOnlyTheFiguresTracklabWrote) {
  const fs::path out = tmp_ / "mine";
  fs::create_directories(out);
  { std::ofstream(out / "speeds.svg") << "<svg>the user's own</svg>\n"; }
  ASSERT_EQ(run("--no-plots --out " + out.string()).rc, 0);
  EXPECT_EQ(tracklab::test::slurp(out / "speeds.svg"), "<svg>the user's own</svg>\n");
  const fs::path drawn = tmp_ / "drawn";
  ASSERT_EQ(run("--out " + drawn.string()).rc, 0);
  ASSERT_TRUE(fs::exists(drawn / "xy.png"));
  ASSERT_EQ(run("--no-plots --out " + drawn.string()).rc, 0);
  EXPECT_FALSE(fs::exists(drawn / "xy.png"))
      << "the earlier run's figure would pass for this one's";
}

// --video onto one of the run's own outputs, or a name that is not .mp4: refused before the run.
TEST_F(ForeignOutputs, AVideoThatIsNotAnMp4IsRefused) {
  const fs::path out = tmp_ / "v";
  for (const std::string& video :
       {(out / "log.csv").string(), (out / "xy.png").string(), (tmp_ / "clip.avi").string()}) {
    const Result r = tracklab::test::tracklab(
        "run --controller pi --trajectory circle "
        "--duration 1 --out " +
        out.string() + " --video " + video);
    EXPECT_EQ(r.rc, 1) << r.output;
    EXPECT_NE(r.output.find("give a FILE.mp4"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out / "log.csv")) << video;
  }
  EXPECT_FALSE(fs::exists(tmp_ / "clip.avi"));
}

// Two servers into one --out wrote over each other's robot-0/log.csv.
TEST_F(ForeignOutputs, ServeTakesTheFolderLock) {
  const fs::path out = tmp_ / "served";
  Process first({TRACKLAB_EXE, "serve", "--listen", "127.0.0.1:0", "--out", out.string()});
  ASSERT_FALSE(first.wait_for(std::regex("Ctrl-C stops"), 60s).empty()) << first.output();
  const Result second = tracklab::test::tracklab(
      "serve --listen 127.0.0.1:0 --duration 1 --out " + out.string(), "timeout -s KILL 60 ");
  EXPECT_EQ(second.rc, 1) << second.output;
  EXPECT_NE(second.output.find("in use by another tracklab process (pid " +
                               std::to_string(first.pid()) + ")"),
            std::string::npos)
      << second.output;
  EXPECT_EQ(first.signal_and_wait(SIGINT, 30s), 0) << first.output();
}

// tune stopped during its first evaluation (here a run that never returns, in its worker
// process): exit code 130 and no claim of a tuned.yaml that was never written.
TEST(CliReliability, TuneInterruptedBeforeItsFirstEvaluationClaimsNoFile) {
  const TempDir tmp("tracklab_reliab_tune");
  const fs::path out = tmp / "t";
  Process tune({TRACKLAB_EXE, "tune", "--config", tracklab::test::world("paper-square.yaml"),
                "--controller", kFaulty, "--params", "x", "--objective", "ise.truth.e_x", "--set",
                "controller.mode=block", "--duration", "100", "--budget", "3", "--no-plots",
                "--out", out.string()});
  ASSERT_FALSE(tune.wait_for(std::regex("faulty: stuck in compute"), 60s).empty()) << tune.output();
  EXPECT_EQ(tune.signal_and_wait(SIGINT, 10s), 130) << tune.output();
  EXPECT_NE(tune.output().find("interrupted before its first evaluation; nothing was written"),
            std::string::npos)
      << tune.output();
  EXPECT_EQ(tune.output().find("tuned.yaml"), std::string::npos) << tune.output();
  EXPECT_FALSE(fs::exists(out / "tuned.yaml"));
}

// SIGTERM mid-comparison (as during `reproduce paper`): the printed table and ise.csv say the runs
// were cut short, instead of standing beside the paper's numbers as if whole.
TEST(CliReliability, ACutShortComparisonIsMarkedInItsTables) {
  const TempDir tmp("tracklab_reliab_compare");
  const fs::path out = tmp / "c";
  Process compare({TRACKLAB_EXE, "compare", "--controllers", "lacr,pi", "--set", "backend=model",
                   "--config", tracklab::test::world("paper-square.yaml"), "--duration", "100000",
                   "--no-plots", "--out", out.string()});
  ASSERT_TRUE(wait_until([&] { return tracklab::test::logging(out / "lacr"); }, 60s))
      << compare.output();
  EXPECT_EQ(compare.signal_and_wait(SIGTERM, 30s), 130) << compare.output();
  EXPECT_NE(compare.output().find("INTERRUPTED: not every run reached its end (lacr interrupted, "
                                  "pi interrupted)"),
            std::string::npos)
      << compare.output();
  const std::vector<std::string> csv = rows(out / "ise.csv");
  ASSERT_FALSE(csv.empty());
  EXPECT_EQ(csv.back(), "status,,,interrupted,interrupted");
}

// A flood of garbage connections is counted, not logged line by line (11 577 in 10 s wrote two
// lines each): the first 20 connection messages of a 10 s stretch are written, then one notice.
TEST(CliReliability, AFloodOfConnectionsIsLoggedThrottled) {
  ServedRamp served;
  for (int i = 0; i < 40; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(served.port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    [[maybe_unused]] const ssize_t n = ::write(fd, "garbage\n", 8);
    ::close(fd);
  }
  ASSERT_TRUE(wait_until([&] { return served.logged("counted, not shown"); }, 30s));
  std::size_t lines = 0, notices = 0;
  {
    std::lock_guard l(served.m);
    for (const auto& line : served.log) {
      lines += line.find(" connected") != std::string::npos ||
               line.find("closing connection") != std::string::npos;
      notices += line.find("counted, not shown") != std::string::npos;
    }
  }
  // 20 per 10 s stretch: one stretch, or two on a slow machine; unthrottled, 80.
  EXPECT_GE(lines, 20u);
  EXPECT_LE(lines, 40u);
  EXPECT_LE(notices, 2u);
}

// A controller that calls exit(0) or _exit(0) mid-run: `run` and `compare` exited 0 with no
// outputs. The command's process waits for its child, which never said it had finished.
class ExitFromTheController : public ::testing::TestWithParam<std::pair<const char*, const char*>> {
};

TEST_P(ExitFromTheController, IsAnError) {
  const auto [command, mode] = GetParam();
  const TempDir tmp("tracklab_reliab_exit");
  const std::string controller =
      std::string(command) == "run" ? " --controller " : " --controllers ";
  const Result r =
      tracklab::test::tracklab(std::string(command) + controller + kFaulty +
                                   " --set backend=model --set controller.mode=" + mode +
                                   " --duration 2 --no-plots --out " + (tmp / "o").string(),
                               "timeout -s KILL 60 ");
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("the command's process ended (exit code 0) before the command had "
                          "finished (a controller calling exit() or _exit()?)"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(tmp / "o" / "metrics.json"));
  EXPECT_FALSE(fs::exists(tmp / "o" / "ise.csv"));
}

INSTANTIATE_TEST_SUITE_P(Commands, ExitFromTheController,
                         ::testing::Values(std::pair{"run", "exit"}, std::pair{"run", "exit0"},
                                           std::pair{"compare", "exit0"}),
                         [](const auto& info) {
                           return std::string(info.param.first) + "_" + info.param.second;
                         });

// serve --lockstep --robots 2: a client on robot 0 turns lockstep (STEP 0), opens, then only
// PULSEs, holding the world. It is let go after --lockstep-hold (0.3 s), so `run --backend arcos`
// on robot 1, whose report deadline is 0.5 s, completes rather than failing with "no motor
// report for 500 ms".
TEST(CliReliability, ALockstepClientThatNeverStepsIsLetGoAndTheOtherRobotRuns) {
  namespace arcos = tracklab::arcos;
  const TempDir tmp("tracklab_reliab_hold");
  Process serve({TRACKLAB_EXE, "serve", "--listen", "127.0.0.1:0", "--robots", "2", "--lockstep",
                 "--physics", "firmware"});
  std::vector<int> ports;
  for (int i = 0; i < 2; ++i) {
    const auto m = serve.wait_for(std::regex("listening on 127\\.0\\.0\\.1:(\\d+)"), 60s);
    ASSERT_FALSE(m.empty()) << serve.output();
    ports.push_back(std::stoi(m[1]));
  }
  Process run({TRACKLAB_EXE, "run", "--backend", "arcos", "--connect",
               "127.0.0.1:" + std::to_string(ports[1]), "--controller", "pi", "--trajectory",
               "line", "--duration", "3", "--no-plots", "--out", (tmp / "run").string()});
  ASSERT_FALSE(serve.wait_for(std::regex("robot 1 .*connected"), 60s).empty()) << serve.output();
  std::this_thread::sleep_for(500ms);  // the run is under way
  arcos::testing::RawClient hog(ports[0]);
  for (std::uint8_t sync = 0; sync < 3; ++sync) {
    hog.send(arcos::command(sync));
    ASSERT_TRUE(hog.next(2000ms));
  }
  hog.send(arcos::command(arcos::cmd::kStep, 0));
  hog.send(arcos::command(arcos::cmd::kOpen));
  bool closed = false;
  for (int k = 0; k < 50 && !closed; ++k) {
    try {
      hog.send(arcos::command(arcos::cmd::kPulse));
      std::uint8_t buf[512];
      hog.t->read(buf, 100ms);
    } catch (const arcos::TransportError&) {
      closed = true;
    }
  }
  EXPECT_TRUE(closed) << "the holder was never let go";
  EXPECT_FALSE(
      serve.wait_for(std::regex("robot 0 .*held the lockstep world for 0\\.[34]\\d s"), 5s).empty())
      << serve.output();
  EXPECT_EQ(run.wait_exit(60s), 0) << run.output();
}

const std::string kSleepy =
    std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_sleepy.so";

// A controller taking 0.5 s per compute over ARCOS against `tracklab serve` at 1x: each period
// acts on the newest report, so the log's rows are the robot's time (about 0.5 s apart once the
// sleeping starts), not a report 0.4 s old at every 0.1 s row; metrics.json counts the reports
// skipped. With the deadline stop (the default), the third late compute stops the robot.
TEST(CliReliability, ASlowControllerOverArcosActsOnTheNewestReport) {
  const TempDir tmp("tracklab_reliab_stale");
  Process serve({TRACKLAB_EXE, "serve", "--listen", "127.0.0.1:0", "--physics", "firmware"});
  const auto m = serve.wait_for(std::regex("listening on 127\\.0\\.0\\.1:(\\d+)"), 60s);
  ASSERT_FALSE(m.empty()) << serve.output();
  const std::string run = "run --backend arcos --connect 127.0.0.1:" + std::string(m[1]) +
                          " --controller " + kSleepy +
                          " --set controller.sleep=0.5 --set controller.after=3 --trajectory line "
                          "--duration 3 --no-plots --out ";
  const Result slow = tracklab::test::tracklab(run + (tmp / "slow").string() + " --deadline 5",
                                               "timeout -s KILL 60 ");
  ASSERT_EQ(slow.rc, 0) << slow.output;
  ASSERT_FALSE(serve.wait_for(std::regex("robot 0 .*client sent CLOSE"), 10s).empty())
      << serve.output();
  const std::vector<std::string> log = rows(tmp / "slow" / "log.csv");
  ASSERT_GT(log.size(), 5u);
  // Rows 0-3 on time (0.1 s apart); from there each row is a 0.5 s compute later. Acting on
  // the oldest report, they were 0.1 s apart throughout and 31 rows long.
  std::vector<double> t;
  for (std::size_t i = 1; i < log.size(); ++i) t.push_back(std::stod(log[i]));
  EXPECT_LT(t.size(), 12u) << "rows 0.1 s apart: acted on old reports";
  for (std::size_t i = 5; i < t.size(); ++i) EXPECT_GE(t[i] - t[i - 1], 0.4 - 1e-9) << i;
  const std::string metrics = tracklab::test::slurp(tmp / "slow" / "metrics.json");
  std::smatch stale;
  ASSERT_TRUE(std::regex_search(metrics, stale, std::regex("\"stale_reports\": (\\d+)")))
      << metrics;
  EXPECT_GE(std::stoi(stale[1]), 10) << metrics;  // about 4 a period over 5 late periods

  const Result stopped =
      tracklab::test::tracklab(run + (tmp / "stop").string(), "timeout -s KILL 60 ");
  EXPECT_EQ(stopped.rc, 4) << stopped.output;
  EXPECT_NE(
      tracklab::test::slurp(tmp / "stop" / "metrics.json").find("\"stopped_by\": \"deadline\""),
      std::string::npos);
  EXPECT_FALSE(serve.wait_for(std::regex("robot 0 .*client sent CLOSE"), 10s).empty())
      << serve.output();
}

}  // namespace
