// The `tracklab` command as a user runs it: outputs, bit-identical replay, Ctrl-C, bad input.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/cli.hpp"
#include "tests/support/command.hpp"

namespace fs = std::filesystem;
using namespace tracklab::test::cli;
using tracklab::test::world;

namespace {

using tracklab::test::tracklab;  // in here: a global one would clash with namespace tracklab

class Cli : public CliTest {};

TEST_F(Cli, RunWritesTheThreeOutputs) {
  const Result r = tracklab("run --config " + world("paper-square.yaml") +
                            " --duration 5 --no-plots --out " + (dir_ / "a").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string log = slurp(dir_ / "a/log.csv");
  EXPECT_EQ(log.substr(0, log.find('\n')),
            "t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,v_cmd,w_cmd,x_true,y_true,theta_true,"
            "v_true,w_true,contact,v_ctl,w_ctl");
  // 5 s at T = 0.1 s: samples at 0, 0.1, ..., 5.0 -> 51 rows after the header.
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 52);
  const std::string metrics = slurp(dir_ / "a/metrics.json");
  EXPECT_NE(metrics.find("\"ise\""), std::string::npos);
  EXPECT_NE(metrics.find("\"interrupted\": false"), std::string::npos) << metrics;
  const std::string run = slurp(dir_ / "a/run.yaml");
  EXPECT_NE(run.find("k_theta:"), std::string::npos) << "every parameter resolved:\n" << run;
  EXPECT_NE(run.find("T: 0.1"), std::string::npos) << run;
}

TEST_F(Cli, ReplayOfRunYamlIsBitIdentical) {
  ASSERT_EQ(tracklab("run --config " + world("paper-circle.yaml") +
                     " --controller pi --duration 8 --no-plots --out " + (dir_ / "a").string())
                .rc,
            0);
  const Result r = tracklab("run --config " + (dir_ / "a/run.yaml").string() +
                            " --no-plots --out " + (dir_ / "b").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "a/log.csv"), slurp(dir_ / "b/log.csv"));
  EXPECT_EQ(slurp(dir_ / "a/metrics.json"), slurp(dir_ / "b/metrics.json"));
  EXPECT_EQ(slurp(dir_ / "a/run.yaml"), slurp(dir_ / "b/run.yaml"));
}

TEST_F(Cli, UnknownKeyIsNamedAndNothingIsWritten) {
  const Result r = tracklab("run --config " + world("paper-square.yaml") +
                            " --set trajectory.sise=3 --out " + (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("trajectory.sise"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

TEST_F(Cli, UnknownControllerParameterIsNamed) {
  const Result r =
      tracklab("run --controller lacr --set controller.k_z=0.5 --out " + (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("k_z"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

TEST_F(Cli, GainOutsideItsRangeIsRefused) {
  const Result r =
      tracklab("run --controller lacr --set controller.k_x=1.5 --out " + (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("k_x"), std::string::npos) << r.output;
}

TEST_F(Cli, MissingControllerIsNamed) {
  const Result r = tracklab("run --controller no-such-controller --out " + (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("no-such-controller"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

// A controller that throws: the error names it, the run stops, the log and the metrics stay.
TEST_F(Cli, ControllerFailureStopsAndKeepsTheLog) {
  const std::string plugin =
      std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_faulty.so";
  const Result r = tracklab("run --controller " + plugin +
                            " --set controller.mode=throw --duration 2 --no-plots --out " +
                            (dir_ / "a").string());
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("faulty"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("compute exploded"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir_ / "a/log.csv"));
  EXPECT_NE(slurp(dir_ / "a/metrics.json").find("compute exploded"), std::string::npos);
}

TEST_F(Cli, BadTrajectoryCsvNamesTheLine) {
  std::ofstream(dir_ / "path.csv") << "t,x,y\n0,0,0\n1,0.3,oops\n";
  const Result r = tracklab("run --trajectory csv:" + (dir_ / "path.csv").string() + " --out " +
                            (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("path.csv:3"), std::string::npos) << r.output;
}

TEST_F(Cli, OddVideoSizeIsRefusedBeforeTheRun) {
  const Result r = tracklab("run --duration 2 --video " + (dir_ / "v.mp4").string() +
                            " --resolution 641x480 --out " + (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_FALSE(fs::exists(dir_ / "a")) << "a refused run leaves no output folder";
  EXPECT_FALSE(fs::exists(dir_ / "v.mp4"));
}

TEST_F(Cli, UnknownCameraIsRefused) {
  const Result r = tracklab("run --duration 2 --video " + (dir_ / "v.mp4").string() +
                            " --camera sideways --out " + (dir_ / "a").string());
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.output.find("top-down"), std::string::npos)
      << "lists the valid cameras: " << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "a/log.csv"));
}

// SIGINT mid-run: the robot is stopped, what ran is logged, metrics say so, exit code 130.
TEST_F(Cli, InterruptKeepsTheLogAndMarksMetrics) {
  const std::string out = (dir_ / "a").string();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    // Long enough that the signal arrives mid-run on any machine.
    execl(TRACKLAB_EXE, TRACKLAB_EXE, "run", "--duration", "100000", "--no-plots", "--out",
          out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until the run is under way (rows in its temporary log), then interrupt it.
  ASSERT_TRUE(wait_until([&] { return logging(dir_ / "a"); }, std::chrono::seconds(60)));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string log = slurp(dir_ / "a/log.csv");
  EXPECT_GT(std::count(log.begin(), log.end(), '\n'), 2) << "rows were logged";
  EXPECT_NE(slurp(dir_ / "a/metrics.json").find("\"interrupted\": true"), std::string::npos);
  EXPECT_TRUE(temp_log(dir_ / "a").empty()) << "no temporary log left";
}

// Recording splits each control period into frames; the physics steps are the same, so the log
// must be too. The video lasts the run: 4 s at 10 fps plus the frame at t = 0.
TEST_F(Cli, RecordingLeavesTheRunUnchanged) {
  ASSERT_EQ(tracklab("run --duration 4 --no-plots --out " + (dir_ / "a").string()).rc, 0);
  const std::string video = (dir_ / "v.mp4").string();
  const Result r = tracklab("run --duration 4 --no-plots --video " + video +
                            " --resolution 320x240 --fps 10 --out " + (dir_ / "b").string());
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(slurp(dir_ / "a/log.csv"), slurp(dir_ / "b/log.csv"));
  FILE* p = popen(("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                   "stream=codec_name,width,height,nb_read_frames -of csv=p=0 " +
                   video)
                      .c_str(),
                  "r");
  ASSERT_NE(p, nullptr);
  char line[256] = {};
  ASSERT_NE(std::fgets(line, sizeof line, p), nullptr);
  pclose(p);
  EXPECT_EQ(std::string(line), "h264,320,240,41\n");
}

// The four ISE numbers of one source ("truth" or "odometry") after `"KEY": {` in a JSON text.
std::map<std::string, double> ise_block(const std::string& json, const std::string& key,
                                        const std::string& source) {
  std::map<std::string, double> out;
  const auto at = json.find("\"" + key + "\": {");
  const auto src = json.find("\"" + source + "\": {", at);
  if (at == std::string::npos || src == std::string::npos) return out;
  for (const char* c : {"e_x", "e_y", "e_v", "e_w"}) {
    const auto k = json.find(std::string("\"") + c + "\": ", src);
    out[c] = std::strtod(json.c_str() + k + std::strlen(c) + 4, nullptr);
  }
  return out;
}

// The same four, recomputed from a log.csv by eq. 43 as the README states it: the mean over the
// run of the squared error, trapezoid rule, against the ground-truth columns.
std::map<std::string, double> ise_from_log(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);  // header: t,x_ref,y_ref,x,y,theta,v,w,v_ref,w_ref,...,x_true(12)..
  std::vector<std::array<double, 5>> e;  // t, e_x, e_y, e_v, e_w
  while (std::getline(in, line)) {
    std::vector<double> f;
    std::istringstream row(line);
    std::string x;
    while (std::getline(row, x, ',')) f.push_back(std::stod(x));
    e.push_back({f[0], f[1] - f[12], f[2] - f[13], f[8] - f[15], f[9] - f[16]});
  }
  std::map<std::string, double> out;
  const char* names[] = {"e_x", "e_y", "e_v", "e_w"};
  for (int c = 0; c < 4; ++c) {
    double sum = 0;
    for (std::size_t k = 1; k < e.size(); ++k)
      sum += 0.5 * (e[k][0] - e[k - 1][0]) *
             (e[k][c + 1] * e[k][c + 1] + e[k - 1][c + 1] * e[k - 1][c + 1]);
    out[names[c]] = sum / (e.back()[0] - e.front()[0]);
  }
  return out;
}

// compare's table is the runs' own numbers: ise.csv, ise.json and each run's metrics.json agree
// to the last digit (all three print the shortest round-trip form), and the truth rows equal
// eq. 43 recomputed here from each run's log.csv (printed to 12 digits: relative 1e-7).
TEST_F(Cli, CompareWritesThePaperShapedTable) {
  const Result r = tracklab("compare --controllers lacr,pi --config " + world("paper-square.yaml") +
                            " --duration 6 --no-plots --out " + dir_.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  for (const char* row : {"e_x", "e_y", "e_v", "e_w"})
    EXPECT_NE(r.output.find(row), std::string::npos) << r.output;
  const std::string csv = slurp(dir_ / "ise.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "component,unit,source,lacr,pi");
  // component,unit,source,lacr,pi rows: 4 odometry then 4 truth.
  std::map<std::string, std::map<std::string, double>> table;  // "source controller" -> e_*
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::istringstream row(line);
    std::string x;
    while (std::getline(row, x, ',')) f.push_back(x);
    ASSERT_EQ(f.size(), 5u) << line;
    table[f[2] + " lacr"][f[0]] = std::stod(f[3]);
    table[f[2] + " pi"][f[0]] = std::stod(f[4]);
    ++rows;
  }
  EXPECT_EQ(rows, 8);
  const std::string json = slurp(dir_ / "ise.json");
  for (const char* ctl : {"lacr", "pi"}) {
    SCOPED_TRACE(ctl);
    const std::string metrics = slurp(dir_ / ctl / "metrics.json");
    const auto recomputed = ise_from_log(slurp(dir_ / ctl / "log.csv"));
    for (const char* source : {"odometry", "truth"}) {
      const auto from_metrics = ise_block(metrics, "ise", source);
      const auto from_json = ise_block(json, ctl, source);
      const auto& from_csv = table[std::string(source) + " " + ctl];
      ASSERT_EQ(from_metrics.size(), 4u) << metrics;
      for (const auto& [c, v] : from_metrics) {
        // The first 6 s are the square's first side: along it the robot lags (e_x > 0); a
        // straight drive leaves the other odometry errors at exactly 0.
        EXPECT_GE(v, 0) << source << " " << c;
        if (c == "e_x") {
          EXPECT_GT(v, 0) << source;
        }
        EXPECT_EQ(from_csv.at(c), v) << source << " " << c;
        EXPECT_EQ(from_json.at(c), v) << source << " " << c;
        if (std::string(source) == "truth") {
          EXPECT_NEAR(recomputed.at(c), v, 1e-7 * v) << c;
        }
      }
    }
  }
  EXPECT_TRUE(fs::exists(dir_ / "lacr/log.csv"));
  EXPECT_TRUE(fs::exists(dir_ / "pi/log.csv"));
}

// A mistyped command is answered with the nearest one (at most two letters off), a word far from
// every command with the list of them; both exit 1 and write nothing.
TEST_F(Cli, AMistypedCommandGetsTheNearestOne) {
  Result r = tracklab("runn --out " + (dir_ / "x").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("'runn' is not a command; did you mean run?"), std::string::npos)
      << r.output;
  r = tracklab("comapre");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("did you mean compare?"), std::string::npos) << r.output;
  r = tracklab("simulate");
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("expected one of identify, run,"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "x"));
}

// Help names what each value is and its range in words, with the default after it, and shows
// flags as flags: no CLI11 type tags (TEXT, FLOAT:..., {false}).
TEST_F(Cli, HelpSaysWhatEachValueIsInWords) {
  const Result r = tracklab("run --help");
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("--duration DURATION"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("a number > 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--config FILE"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(default runs/latest)"), std::string::npos) << r.output;
  for (const char* tag : {"TEXT", "FLOAT", "INT:", "{false}", "=30"})
    EXPECT_EQ(r.output.find(tag), std::string::npos) << tag << " in\n" << r.output;
  // The range printed is the range taken: --samples refuses 0, so its help says >= 1.
  const Result sweep = tracklab("sweep --help");
  EXPECT_NE(sweep.output.find("Random draws per grid point (default 1); a whole number ≥ 1"),
            std::string::npos)
      << sweep.output;
}

// Camera, size and frame rate without --video or --snapshot would record nothing: refused before
// anything runs, the output folder not made.
TEST_F(Cli, RecordingFlagsWithoutARecordingAreRefused) {
  for (const char* flag : {"--camera follow", "--resolution 640x480", "--fps 10"}) {
    const Result r =
        tracklab(std::string("run --duration 1 ") + flag + " --out " + (dir_ / "x").string());
    EXPECT_EQ(r.rc, 1) << flag;
    EXPECT_NE(r.output.find("only with --video FILE.mp4 or --snapshot"), std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(dir_ / "x")) << flag;
  }
}

// The default --out is reused by every run that names none: the second says so, once.
TEST_F(Cli, ASecondRunIntoTheDefaultFolderSaysItReplacesTheFirst) {
  const std::string in_dir = "cd " + dir_.string() + " && ";
  const Result first = tracklab("run --duration 1 --no-plots", in_dir);
  ASSERT_EQ(first.rc, 0) << first.output;
  EXPECT_EQ(first.output.find("note:"), std::string::npos) << first.output;
  const Result second = tracklab("run --duration 1 --no-plots", in_dir);
  ASSERT_EQ(second.rc, 0) << second.output;
  const std::string note = "runs/latest (the default --out) holds an earlier run";
  const auto at = second.output.find(note);
  EXPECT_NE(at, std::string::npos) << second.output;
  EXPECT_EQ(second.output.find(note, at + 1), std::string::npos) << second.output;
  // An --out given is the user's choice: no note.
  ASSERT_EQ(tracklab("run --duration 1 --no-plots --out runs/latest2", in_dir).rc, 0);
  const Result again = tracklab("run --duration 1 --no-plots --out runs/latest2", in_dir);
  EXPECT_EQ(again.output.find("note:"), std::string::npos) << again.output;
}

}  // namespace
