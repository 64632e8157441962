// The command's rough edges as a new user meets them, runs that can be traced (run.yaml's
// provenance), and the report page compare writes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "controllers/tracklab/controller.h"
#include "render/image.hpp"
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

class CliEdges : public ::testing::Test {
 protected:
  std::string world(const char* name) const {
    return (fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / name).string();
  }
  std::string out(const char* name) const { return (dir_ / name).string(); }
  TempDir tmp_{"tracklab_cli_edges"};
  fs::path dir_ = tmp_.path();
};

// The value of `key: ` on its own line in a YAML text ("" if absent).
std::string yaml_value(const std::string& text, const std::string& key) {
  const auto at = text.find("\n" + key + ": ");
  if (at == std::string::npos) return "";
  const auto from = at + key.size() + 3;
  return text.substr(from, text.find('\n', from) - from);
}

TEST_F(CliEdges, OutOfRangeDurationIsPlainWordsAndExitOne) {
  const Result r = tracklab("run --duration -1 --out " + out("a"));
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("tracklab: error: --duration: expected a number > 0, got -1"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("1797693"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

TEST_F(CliEdges, EveryNumericFlagSaysWhatItExpected) {
  // One of each kind: a range of reals, a whole-number range, a count, a value with no range of
  // its own, not a number at all.
  const std::pair<std::string, std::string> cases[] = {
      {"run --fps 0 --duration 1", "--fps: expected a whole number from 1 to 1000, got 0"},
      {"run --duration nan", "--duration: expected a number > 0, got nan"},
      {"compare --duration 0", "--duration: expected a number > 0, got 0"},
      {"sweep --jobs -2 --out " + out("s"), "--jobs: expected a whole number \u2265 0, got -2"},
      {"sweep --samples 1.5 --out " + out("s"), "--samples: expected a whole number"},
      {"reproduce paper --budget 0", "--budget: expected a whole number \u2265 1, got 0"},
      {"plot --width 10 " + out("p"), "--width: expected a whole number from 400 to 8000, got 10"},
      {"identify --v-step fast", "--v-step: expected a number, got fast"},
      {"tune --duration -3", "--duration: expected a number > 0, got -3"},
  };
  for (const auto& [args, message] : cases) {
    const Result r = tracklab(args);
    EXPECT_EQ(r.rc, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find("tracklab: error: " + message), std::string::npos) << args << "\n"
                                                                               << r.output;
    EXPECT_EQ(r.output.find("not in range"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("Could not convert"), std::string::npos) << r.output;
  }
}

TEST_F(CliEdges, ControllerAndTrajectoryErrorsNameTheirFlags) {
  Result r = tracklab("run --controller nosuch --duration 1 --out " + out("a"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("tracklab: error: --controller nosuch: "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("controller.name"), std::string::npos) << r.output;
  r = tracklab("run --trajectory zigzag --duration 1 --out " + out("a"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("--trajectory zigzag"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("--set"), std::string::npos) << r.output;
  r = tracklab("compare --controllers lacr --trajectory zigzag --duration 1 --out " + out("c"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("--trajectory zigzag"), std::string::npos) << r.output;
}

TEST_F(CliEdges, SnapshotJpgIsAJpegOfTheSameFrame) {
  const std::string a = out("a");
  const Result r = tracklab("run --config " + world("paper-square.yaml") +
                            " --duration 1 --no-plots --resolution 160x120 --snapshot 0.5:" + a +
                            "/f.jpg --snapshot 0.5:" + a + "/f.png --out " + a);
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string bytes = slurp(dir_ / "a/f.jpg");
  ASSERT_GE(bytes.size(), 3u);
  EXPECT_EQ(bytes.substr(0, 3), "\xFF\xD8\xFF") << "JPEG start-of-image marker";
  const tracklab::render::Image jpg = tracklab::render::read_jpeg(dir_ / "a/f.jpg");
  const tracklab::render::Image png = tracklab::render::read_png(dir_ / "a/f.png");
  ASSERT_EQ(jpg.width, 160);
  ASSERT_EQ(jpg.height, 120);
  ASSERT_EQ(png.rgba.size(), jpg.rgba.size());
  // Quality 90 scales the standard quantisation tables to 20 %: steps of 2-5 levels at low
  // frequencies, so the mean error over the frame stays within a few levels of 255. A PNG's
  // bytes read as JPEG would have failed above; another frame would differ by tens of levels.
  double sum = 0;
  for (std::size_t i = 0; i < png.rgba.size(); ++i)
    if (i % 4 != 3) sum += std::abs(int(png.rgba[i]) - int(jpg.rgba[i]));
  EXPECT_LT(sum / (png.rgba.size() * 3 / 4), 4.0);
}

TEST_F(CliEdges, SnapshotOfAnUnknownFormatIsRefusedBeforeTheRun) {
  const Result r = tracklab("run --duration 1 --no-plots --snapshot 0.5:" + out("a") +
                            "/f.gif --out " + out("a"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.output.find("expected a .png, .jpg or .jpeg file name"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "a"));
}

TEST_F(CliEdges, RerunLeavesNoStaleFigure) {
  const std::string args =
      "run --config " + world("paper-square.yaml") + " --duration 1 --out " + out("a");
  ASSERT_EQ(tracklab(args).rc, 0);
  ASSERT_TRUE(fs::exists(dir_ / "a/xy.png"));
  ASSERT_TRUE(fs::exists(dir_ / "a/speeds.svg"));
  const Result r = tracklab(args + " --no-plots");
  ASSERT_EQ(r.rc, 0) << r.output;
  for (const char* f : {"xy.png", "xy.svg", "speeds.png", "speeds.svg", "errors.png", "errors.svg"})
    EXPECT_FALSE(fs::exists(dir_ / "a" / f)) << f << " from the first run is still there";
  EXPECT_TRUE(fs::exists(dir_ / "a/log.csv"));
}

TEST_F(CliEdges, DurationOffTheGridOfPeriodsIsRoundedWithANotice) {
  // T = 0.1 s: 1.04 s is 10.4 periods; the run ends at the nearest whole period, 1 s.
  const Result r = tracklab("run --config " + world("paper-square.yaml") +
                            " --duration 1.04 --no-plots --out " + out("a"));
  ASSERT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("--duration 1.04 s is not a whole number of periods (T = 0.1 s): the "
                          "run ends at t = 1 s (10 periods)"),
            std::string::npos)
      << r.output;
  const std::string log = slurp(dir_ / "a/log.csv");
  // Rows at t = 0, 0.1, ..., 1.0: 11 after the header; the last one at t = 1.
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 12);
  const auto last = log.rfind('\n', log.size() - 2);
  EXPECT_EQ(std::stod(log.substr(last + 1)), 1.0);
  // A whole number of periods gets no notice.
  const Result whole = tracklab("run --config " + world("paper-square.yaml") +
                                " --duration 1 --no-plots --out " + out("b"));
  EXPECT_EQ(whole.output.find("whole number of periods"), std::string::npos) << whole.output;
}

TEST_F(CliEdges, ReferenceFasterThanTheRobotIsWarnedWithTheLimit) {
  // The profile's trans_vel_max is 1.0 m/s (robots/pioneer3dx/profile.yaml, ARCOS's default).
  const Result r = tracklab("run --config " + world("paper-square.yaml") +
                            " --set trajectory.speed=50 --duration 1 --no-plots --out " + out("a"));
  EXPECT_NE(r.output.find("tracklab: warning: the reference moves at up to 50 m/s"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("v_max = 1 m/s"), std::string::npos) << r.output;
  const Result ok = tracklab("run --config " + world("paper-square.yaml") +
                             " --duration 1 --no-plots --out " + out("b"));
  EXPECT_EQ(ok.output.find("warning"), std::string::npos) << ok.output;
}

TEST_F(CliEdges, RunYamlRecordsThePluginAndReplayWithAnotherBinaryWarns) {
  // A copy of the built-in, loaded by path, so the test can change the binary afterwards.
  const fs::path plugin = dir_ / "libtracklab_lacr.so";
  fs::copy_file(fs::path(TRACKLAB_BUILD_PLUGIN_DIR) / "libtracklab_lacr.so", plugin);
  const Result r = tracklab("run --config " + world("paper-square.yaml") + " --controller " +
                            plugin.string() + " --duration 1 --no-plots --out " + out("a"));
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string yaml = slurp(dir_ / "a/run.yaml");
  // The hash computed by coreutils' sha256sum, not by tracklab.
  const Result sum = run_command("sha256sum", plugin.string());
  ASSERT_EQ(sum.rc, 0);
  const std::string sha = sum.output.substr(0, 64);
  EXPECT_EQ(yaml_value(yaml, "    sha256"), sha) << yaml;
  EXPECT_EQ(yaml_value(yaml, "    path"), fs::canonical(plugin).string()) << yaml;
  EXPECT_EQ(yaml_value(yaml, "    abi_version"), std::to_string(TRACKLAB_CONTROLLER_ABI_VERSION));
  EXPECT_NE(yaml_value(yaml, "  tracklab").find("0."), std::string::npos) << yaml;

  // Same binary: a silent, bit-identical replay.
  Result replay = tracklab("run --config " + out("a") + "/run.yaml --no-plots --out " + out("b"));
  ASSERT_EQ(replay.rc, 0) << replay.output;
  EXPECT_EQ(replay.output.find("warning"), std::string::npos) << replay.output;
  EXPECT_EQ(slurp(dir_ / "a/log.csv"), slurp(dir_ / "b/log.csv"));

  // Another binary at the same path (rebuilt): a trailing byte changes the hash, not the code.
  { std::ofstream(plugin, std::ios::app) << '\n'; }
  const std::string new_sha = run_command("sha256sum", plugin.string()).output.substr(0, 64);
  ASSERT_NE(new_sha, sha);
  replay = tracklab("run --config " + out("a") + "/run.yaml --no-plots --out " + out("c"));
  ASSERT_EQ(replay.rc, 0) << replay.output;
  EXPECT_NE(replay.output.find("tracklab: warning: "), std::string::npos) << replay.output;
  EXPECT_NE(replay.output.find(sha), std::string::npos) << replay.output;
  EXPECT_NE(replay.output.find(new_sha), std::string::npos) << replay.output;
  EXPECT_EQ(yaml_value(slurp(dir_ / "c/run.yaml"), "    sha256"), new_sha);
}

TEST_F(CliEdges, HardwareRunYamlRecordsTheConnectionAndTheRobotsIdentity) {
  // `serve` on a kernel-chosen port, named robo-7 in its SYNC2 reply, in lockstep (the world
  // waits for each command: no dependence on machine speed); the test waits for its port line
  // under a deadline, then drives it for 1 s.
  const std::string log = (dir_ / "serve.log").string();
  const fs::path script = dir_ / "hw.sh";
  std::ofstream(script) << "exe=\"$1\"; log=\"$2\"; out=\"$3\"\n"
                        << R"(
"$exe" serve --listen 127.0.0.1:0 --lockstep --name robo-7 --duration 60 2>"$log" &
pid=$!
port=
for i in $(seq 400); do
  port=$(sed -n 's/.*listening on 127\.0\.0\.1:\([0-9]*\).*/\1/p' "$log" | head -n1)
  [ -n "$port" ] && break
  sleep 0.05
done
"$exe" run --backend arcos --lockstep --connect "127.0.0.1:$port" --controller lacr \
  --trajectory square --duration 1 --no-plots --out "$out"
rc=$?
kill $pid; wait $pid
echo "port=$port"
exit $rc
)";
  const Result r =
      run_command("sh", script.string() + " " TRACKLAB_EXE " " + log + " " + out("hw"));
  ASSERT_EQ(r.rc, 0) << r.output << slurp(log);
  const std::string yaml = slurp(dir_ / "hw/run.yaml");
  const auto port = r.output.substr(r.output.rfind("port=") + 5);
  EXPECT_EQ(yaml_value(yaml, "    connect"), "127.0.0.1:" + port.substr(0, port.find('\n')))
      << yaml;
  EXPECT_EQ(yaml_value(yaml, "    name"), "robo-7") << yaml;
  // serve's defaults for the other two SYNC2 strings (sim/hardware/arcos/packets.hpp, Identity).
  EXPECT_EQ(yaml_value(yaml, "    type"), "Pioneer") << yaml;
  EXPECT_EQ(yaml_value(yaml, "    subtype"), "p3dx-sh") << yaml;
}

TEST_F(CliEdges, CompareWritesAReportPage) {
  const Result r = tracklab("compare --controllers lacr,pi --config " + world("paper-square.yaml") +
                            " --duration 1 --out " + out("c"));
  ASSERT_EQ(r.rc, 0) << r.output;
  const std::string html = slurp(dir_ / "c/index.html");
  EXPECT_NE(html.find("<th>lacr</th><th>pi</th>"), std::string::npos) << html;
  EXPECT_NE(html.find("<img src=\"xy.png\""), std::string::npos);
  EXPECT_NE(html.find("lacr: run.yaml"), std::string::npos);
  EXPECT_NE(html.find("<h2>Versions</h2>"), std::string::npos);
  EXPECT_EQ(html.find("<video"), std::string::npos) << "no video was recorded";
}

}  // namespace
