// The README's headline claims, each run as a user would: `reproduce paper` (on a shortened
// schedule) prints tables that are its runs' metrics.json and conclusions that follow from
// them; `identify` reads the profile's models back from the simulated robot and `--models FILE`
// reaches the controller; the figures of run, `tracklab plot`, --snapshot and --camera follow.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli.hpp"
#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;
using tracklab::test::Result;
using tracklab::test::slurp;
using tracklab::test::TempDir;
using tracklab::test::world;

namespace {

using tracklab::test::tracklab;  // in here: a global one would clash with namespace tracklab

// The ISE `source` block's four numbers from a metrics.json.
std::map<std::string, double> metrics_ise(const fs::path& metrics, const std::string& source) {
  const std::string j = slurp(metrics);
  std::map<std::string, double> out;
  const auto at = j.find("\"ise\": {");
  const auto src = j.find("\"" + source + "\": {", at);
  if (at == std::string::npos || src == std::string::npos) return out;
  for (const char* c : {"e_x", "e_y", "e_v", "e_w"}) {
    const auto k = j.find(std::string("\"") + c + "\": ", src);
    out[c] = std::strtod(j.c_str() + k + std::strlen(c) + 4, nullptr);
  }
  return out;
}

// A printed ISE table: its title, its controllers, and per row (e_x...) the controllers' values.
struct PrintedTable {
  std::string title;
  std::vector<std::string> controllers;
  std::map<std::string, std::vector<double>> rows;
};

std::vector<PrintedTable> printed_tables(const std::string& out) {
  std::vector<PrintedTable> tables;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    const auto at = line.find(" - ISE (paper eq. 43), odometry");
    if (at == std::string::npos) continue;
    PrintedTable t;
    t.title = line.substr(0, at);
    std::getline(in, line);  // "      unit   lacr lacr-kinematic  paper lacr ..."
    std::istringstream head(line);
    std::string w;
    head >> w;  // "unit"
    while (head >> w && w != "paper") t.controllers.push_back(w);
    for (int r = 0; r < 4 && std::getline(in, line); ++r) {
      std::istringstream row(line);
      std::string name, unit;
      row >> name >> unit;
      double v = 0;
      for (std::size_t c = 0; c < t.controllers.size() && row >> v; ++c) t.rows[name].push_back(v);
    }
    tables.push_back(t);
  }
  return tables;
}

// `reproduce paper` on a 20 s schedule (every run's duration, by --set): four tables, each
// printed to 4 decimals from its runs' metrics.json (odometry ISE, as the paper measured); and
// every printed check says what those numbers say.
TEST(CliClaims, ReproducePaperPrintsItsRunsMetricsAndConclusionsThatFollowFromThem) {
  const TempDir tmp("tracklab_cli_claims");
  const fs::path out = tmp / "paper";
  const Result r = tracklab("reproduce paper --set duration=20 --out " + out.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  const auto tables = printed_tables(r.output);
  ASSERT_EQ(tables.size(), 4u) << r.output;
  const char* dirs[] = {"table1-square-model", "table1-square", "table2-square", "table2-circle"};
  const std::vector<std::vector<std::string>> controllers = {
      {"lacr", "lacr-kinematic"}, {"lacr", "lacr-kinematic"}, {"pi", "lacr"}, {"pi", "lacr"}};
  std::map<std::string, std::map<std::string, double>> ise;  // "dir/controller" -> e_*
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(tables[i].title);
    ASSERT_EQ(tables[i].controllers, controllers[i]);
    for (std::size_t c = 0; c < controllers[i].size(); ++c) {
      const fs::path m = out / dirs[i] / controllers[i][c] / "metrics.json";
      const auto values = metrics_ise(m, "odometry");
      ASSERT_EQ(values.size(), 4u) << m;
      ise[std::string(dirs[i]) + "/" + controllers[i][c]] = values;
      for (const auto& [name, v] : values) {
        ASSERT_EQ(tables[i].rows.at(name).size(), controllers[i].size()) << name;
        // %.4f: within half the last printed digit.
        EXPECT_NEAR(tables[i].rows.at(name)[c], v, 0.5e-4 + 1e-12)
            << controllers[i][c] << " " << name;
      }
    }
  }
  // The checks: Table 1's "within 25 %" per component and plant, Table 2's "lacr's e_w below
  // pi's" per trajectory, each [ok] exactly when the metrics say so.
  const std::regex t1(
      R"(\[(ok|DIFF)\]\s+Table 1 (e_\w), (model plant|Bullet robot): lacr and lacr-kinematic within 25 % \(([0-9.]+) %\))");
  const std::regex t2(
      R"(\[(ok|DIFF)\]\s+Table 2 (square|circle), Bullet robot: lacr's e_w ISE below pi's \(([^ ]+) vs ([^ )]+)\))");
  int n1 = 0, n2 = 0;
  for (std::sregex_iterator it(r.output.begin(), r.output.end(), t1), end; it != end; ++it, ++n1) {
    const auto& m = *it;
    const std::string dir = m[3] == "model plant" ? "table1-square-model" : "table1-square";
    const double l = ise[dir + "/lacr"][m[2]], k = ise[dir + "/lacr-kinematic"][m[2]];
    const double rel = std::abs(l - k) / k;
    EXPECT_NEAR(std::stod(m[4]), 100 * rel, 0.05 + 1e-9) << m[0];
    EXPECT_EQ(m[1] == "ok", rel <= 0.25) << m[0];
  }
  for (std::sregex_iterator it(r.output.begin(), r.output.end(), t2), end; it != end; ++it, ++n2) {
    const auto& m = *it;
    const std::string dir = "table2-" + std::string(m[2]);
    const double lacr_w = ise[dir + "/lacr"]["e_w"], pi_w = ise[dir + "/pi"]["e_w"];
    EXPECT_NEAR(std::stod(m[3]), lacr_w, 5e-4 * lacr_w) << m[0];  // %.4g
    EXPECT_NEAR(std::stod(m[4]), pi_w, 5e-4 * pi_w) << m[0];
    EXPECT_EQ(m[1] == "ok", lacr_w < pi_w) << m[0];
    // The README's conclusion holds on the shortened schedule too: pi's Ziegler-Nichols angular
    // loop overshoots every heading change that lacr's model-based loop takes without.
    EXPECT_EQ(m[1], "ok") << m[0];
  }
  EXPECT_EQ(n1, 8) << r.output;
  EXPECT_EQ(n2, 2) << r.output;
  EXPECT_TRUE(fs::exists(out / "index.html"));
}

// The first number after `key:` in a YAML text, NaN if absent.
double yaml_number(const std::string& text, const std::string& after, const std::string& key) {
  const auto at = text.find(after);
  const auto k = text.find(key + ":", at == std::string::npos ? 0 : at);
  if (at == std::string::npos || k == std::string::npos) return NAN;
  return std::strtod(text.c_str() + k + key.size() + 1, nullptr);
}

// identify on the simulated robot reads back what the profile's firmware does: gain 1 (the
// speed loop holds the set-point), t0 the command latency (0.22 s, 0.32 s), and tau the
// reaction-curve reading of the acceleration ramp, 0.52 T (T = 0.3 m/s / 0.3 m/s^2 = 1 s;
// 0.5 rad/s / 100 deg/s^2 = 0.286 s). Then --models FILE reaches lacr: a file with the dead
// times changed gives another run, the identified file the run.yaml records.
TEST(CliClaims, IdentifyReadsTheProfileBackAndModelsFeedARun) {
  const TempDir tmp("tracklab_cli_claims");
  const fs::path models = tmp / "models.yaml";
  const Result id = tracklab("identify --out " + models.string());
  ASSERT_EQ(id.rc, 0) << id.output;
  const std::string y = slurp(models);
  EXPECT_NEAR(yaml_number(y, "linear", "k"), 1.0, 0.01) << y;
  EXPECT_NEAR(yaml_number(y, "linear", "tau"), 0.52 * 1.0, 0.03) << y;
  EXPECT_NEAR(yaml_number(y, "linear", "t0"), 0.22, 0.02) << y;
  EXPECT_NEAR(yaml_number(y, "angular", "k"), 1.0, 0.01) << y;
  EXPECT_NEAR(yaml_number(y, "angular", "tau"), 0.52 * 0.2865, 0.015) << y;
  EXPECT_NEAR(yaml_number(y, "angular", "t0"), 0.32, 0.02) << y;
  EXPECT_TRUE(fs::exists(tmp / "models-steps.csv"));

  const std::string run = "run --controller lacr --trajectory square --duration 8 --no-plots ";
  ASSERT_EQ(tracklab(run + "--out " + (tmp / "profile").string()).rc, 0);
  const Result with =
      tracklab(run + "--models " + models.string() + " --out " + (tmp / "identified").string());
  ASSERT_EQ(with.rc, 0) << with.output;
  // A models file whose linear dead time is twice the identified one: lacr's inner loop is built
  // on it, so its commands differ from the first period of motion on.
  std::string doubled = y;  // linear: {k: 1, tau: 0.5235, t0: 0.2185}
  const auto t0 = doubled.find("t0: ", doubled.find("linear"));
  ASSERT_NE(t0, std::string::npos) << y;
  const auto end = doubled.find_first_of(",}\n", t0);
  doubled.replace(t0, end - t0, "t0: 0.44");
  std::ofstream(tmp / "slow.yaml") << doubled;
  ASSERT_EQ(tracklab(run + "--models " + (tmp / "slow.yaml").string() + " --out " +
                     (tmp / "slow").string())
                .rc,
            0);
  const std::string a = slurp(tmp / "identified/log.csv"), b = slurp(tmp / "slow/log.csv");
  ASSERT_FALSE(a.empty());
  EXPECT_NE(a, b) << "--models changed nothing";
  // run.yaml records the models the controller was given: the identified ones, the slow file's
  // dead time.
  EXPECT_NEAR(yaml_number(slurp(tmp / "identified/run.yaml"), "controller", "t0_v"),
              yaml_number(y, "linear", "t0"), 1e-12);
  EXPECT_DOUBLE_EQ(yaml_number(slurp(tmp / "slow/run.yaml"), "controller", "t0_v"), 0.44);
}

// A PNG is real when it decodes to the size asked for and holds more than a background: ffprobe
// reads the size (the same decoder a viewer uses).
std::string probe(const fs::path& f) {
  const Result r = tracklab::test::run_command(
      "ffprobe",
      "-v error -select_streams v:0 -show_entries stream=width,height -of csv=p=0 " + f.string());
  return r.rc == 0 ? r.output : "ffprobe failed: " + r.output;
}

// run writes the xy, speeds and errors figures (PNG and SVG) unless --no-plots; `tracklab plot`
// redraws the same files from log.csv; --snapshot with --camera follow writes a frame.
TEST(CliClaims, FiguresFromRunPlotAndSnapshot) {
  const TempDir tmp("tracklab_cli_claims");
  const fs::path a = tmp / "a";
  const Result r = tracklab(
      "run --controller lacr --trajectory circle --duration 4 "
      "--resolution 320x240 --camera follow --snapshot 2:" +
      (tmp / "follow.png").string() + " --out " + a.string());
  ASSERT_EQ(r.rc, 0) << r.output;
  for (const char* f : {"xy", "speeds", "errors"}) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path p = a / (std::string(f) + ext);
      ASSERT_TRUE(fs::exists(p)) << p << "\n" << r.output;
      EXPECT_GT(fs::file_size(p), 2000u) << p;
    }
  }
  EXPECT_EQ(probe(tmp / "follow.png"), "320,240\n");
  // plot redraws them from the log alone: remove them, plot, they are back, same size as asked.
  for (const char* f : {"xy.png", "speeds.png", "errors.png", "xy.svg"}) fs::remove(a / f);
  const Result p = tracklab("plot " + a.string());
  ASSERT_EQ(p.rc, 0) << p.output;
  for (const char* f : {"xy.png", "speeds.png", "errors.png", "xy.svg"})
    EXPECT_TRUE(fs::exists(a / f)) << f << "\n" << p.output;
  EXPECT_EQ(probe(a / "xy.png"), "1200,800\n");
}

}  // namespace
