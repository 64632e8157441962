// The sweep engine in-process on the Bullet robot: runs.csv byte-identical whatever the job
// count, a failing or diverged run as a row, a stopped sweep resumed to the same runs.csv with
// only the missing runs run, bad values refused before anything runs, and the summary checked
// against statistics worked out here from runs.csv. Runs are 4 s (41 periods) to stay fast.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sim/batch/sweep.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

using tracklab::test::slurp;

std::vector<std::vector<std::string>> read_csv(const fs::path& f) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(slurp(f));
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields(1);
    bool quoted = false;
    for (char c : line) {
      if (c == '"')
        quoted = !quoted;
      else if (c == ',' && !quoted)
        fields.emplace_back();
      else
        fields.back() += c;
    }
    out.push_back(fields);
  }
  return out;
}

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<std::size_t>(it - header.begin());
}

const std::string kFaulty =
    std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_faulty.so";

// Two controllers x 2 gains x 2 random floors: 8 short runs.
SweepSpec small_spec() {
  SweepSpec spec;
  spec.config = fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / "paper-square.yaml";
  spec.controllers = {"lacr", "lacr-kinematic"};
  spec.grid = {parse_grid("controller.k_x=0.8,0.9")};
  spec.random = {parse_random("world.floor_friction=uniform(0.6,1)")};
  spec.samples = 2;
  spec.set = {"duration=4"};
  spec.keep = "none";
  return spec;
}

// Counts the points it is given, then runs them on threads.
class CountingRunner : public PointRunner {
 public:
  explicit CountingRunner(unsigned jobs) : inner_(make_thread_runner(jobs)) {}
  void run(const SweepSpec& spec, const std::vector<SweepPoint>& points,
           const PointOptions& options, const std::function<void(const SweepRow&)>& done) override {
    for (const SweepPoint& p : points) given.insert(p.index);
    inner_->run(spec, points, options, done);
  }
  std::set<std::size_t> given;

 private:
  std::unique_ptr<PointRunner> inner_;
};

SweepResult sweep(const SweepSpec& spec, const fs::path& out, unsigned jobs, bool plots = false) {
  SweepOptions o;
  o.out_dir = out;
  o.plots = plots;
  const auto runner = make_thread_runner(jobs);
  return run_sweep(spec, o, *runner);
}

TEST(Sweep, RunsCsvIsByteIdenticalForOneAndTwoJobs) {
  TempDir tmp("tracklab_sweep");
  const SweepResult one = sweep(small_spec(), tmp / "one", 1);
  const SweepResult two = sweep(small_spec(), tmp / "two", 2);
  ASSERT_TRUE(one.complete);
  ASSERT_TRUE(two.complete);
  const std::string a = slurp(tmp / "one" / "runs.csv"), b = slurp(tmp / "two" / "runs.csv");
  EXPECT_EQ(a, b);
  EXPECT_EQ(slurp(tmp / "one" / "summary.csv"), slurp(tmp / "two" / "summary.csv"));
  EXPECT_FALSE(fs::exists(tmp / "one" / "runs.csv.partial"));

  const auto rows = read_csv(tmp / "one" / "runs.csv");
  ASSERT_EQ(rows.size(), 1u + 8u);
  const auto& h = rows[0];
  const std::vector<std::string> lead{
      "index", "seed", "controller", "controller.k_x", "world.floor_friction", "status", "error"};
  ASSERT_GE(h.size(), lead.size());
  EXPECT_EQ(std::vector<std::string>(h.begin(), h.begin() + 7), lead);
  // The metrics sorted by name, then the row's fingerprint (what --resume checks it against).
  EXPECT_TRUE(std::is_sorted(h.begin() + 7, h.end() - 1));
  EXPECT_EQ(h.back(), "fingerprint");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i][0], std::to_string(i - 1));
    EXPECT_EQ(rows[i][5], "complete") << rows[i][6];
  }
  // Common random numbers: row i and row i + 4 (the other controller) meet the same floor, and
  // the two gains (rows 0-1 and 2-3) too.
  for (std::size_t i = 1; i <= 4; ++i) EXPECT_EQ(rows[i][4], rows[i + 4][4]);
  EXPECT_EQ(rows[1][4], rows[3][4]);
  EXPECT_NE(rows[1][4], rows[2][4]);
  // sweep.yaml is the resolved spec: it reads back equal, config absolute.
  const SweepSpec back = load_sweep_spec(tmp / "one" / "sweep.yaml");
  EXPECT_EQ(back, resolve_spec(small_spec()));
  EXPECT_TRUE(back.config.is_absolute());
}

TEST(Sweep, FailingPointsAreRowsNotTheEnd) {
  TempDir tmp("tracklab_sweep");
  SweepSpec spec;
  spec.config = fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / "paper-square.yaml";
  spec.controllers = {kFaulty};
  spec.grid = {parse_grid("controller.mode=throw,fail,ok")};
  spec.set = {"duration=4", "controller.x=0.3"};
  spec.keep = "failed";
  const SweepResult r = sweep(spec, tmp / "s", 2);
  ASSERT_TRUE(r.complete);
  ASSERT_EQ(r.rows.size(), 3u);
  EXPECT_EQ(r.rows[0].status, "failed");
  EXPECT_NE(r.rows[0].error.find("compute exploded"), std::string::npos) << r.rows[0].error;
  EXPECT_EQ(r.rows[1].status, "failed");
  EXPECT_NE(r.rows[1].error.find("lost track on purpose"), std::string::npos) << r.rows[1].error;
  EXPECT_EQ(r.rows[2].status, "complete") << r.rows[2].error;
  // --keep failed: only the failed runs keep their folder, with the log up to the failure.
  EXPECT_TRUE(fs::exists(tmp / "s" / "runs" / "0" / "log.csv"));
  EXPECT_TRUE(fs::exists(tmp / "s" / "runs" / "1" / "metrics.json"));
  EXPECT_FALSE(fs::exists(tmp / "s" / "runs" / "2"));
  EXPECT_FALSE(fs::exists(tmp / "s" / "runs" / "2.running"));
  ASSERT_EQ(r.summary.size(), 1u);
  EXPECT_EQ(r.summary[0].runs, 3u);
  EXPECT_EQ(r.summary[0].failures, 2u);
  EXPECT_EQ(r.summary[0].metrics.at("ise.truth.e_x").count, 1u);
  EXPECT_EQ(r.summary[0].metrics.at("ise.truth.e_x").failures, 2u);
}

TEST(Sweep, ARobotFarFromItsReferenceIsDiverged) {
  // The faulty plugin in mode ok drives straight on at v_cmd = x. On the square the reference
  // leaves along +x at 0.3 m/s, and so does the robot, but the firmware ramps its speed at
  // trans_accel = 0.3 m/s^2 up to trans_vel_max = 1 m/s: at x = 1 it has covered
  // 0.5 * 0.3 * (10/3)^2 + 1 * (4 - 10/3) = 2.333 m after 4 s, the reference 1.2 m, so it is
  // 1.133 m ahead less its latency and motor lag (under 0.2 s at 1 m/s: 0.2 m).
  SweepSpec spec;
  spec.config = fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / "paper-square.yaml";
  spec.controllers = {kFaulty};
  spec.set = {"duration=4", "controller.x=1", "pose_source=truth"};
  const SweepPoint point = expand(spec).front();
  PointOptions o;
  const SweepRow fine = run_point(spec, point, o);
  ASSERT_EQ(fine.status, "complete") << fine.error;
  const double e = fine.metrics.at("max_position_error.truth");
  EXPECT_GT(e, 1.133 - 0.2);
  EXPECT_LT(e, 1.133);
  o.diverged_position_error = 0.5;
  const SweepRow diverged = run_point(spec, point, o);
  EXPECT_EQ(diverged.status, "failed");
  EXPECT_NE(diverged.error.find("diverged"), std::string::npos) << diverged.error;
  // A bad value is a failed row too, never an exception.
  SweepSpec bad = spec;
  bad.set.push_back("controller.x=-3");
  const SweepRow refused = run_point(bad, point, PointOptions{});
  EXPECT_EQ(refused.status, "failed");
  EXPECT_NE(refused.error.find("x"), std::string::npos);
  EXPECT_TRUE(refused.metrics.empty());
}

TEST(Sweep, AStoppedSweepResumesToTheSameRunsCsvRunningOnlyWhatIsMissing) {
  TempDir tmp("tracklab_sweep");
  const SweepSpec spec = small_spec();
  ASSERT_TRUE(sweep(spec, tmp / "whole", 2).complete);

  // Stop after three rows: the fourth may be running and is then lost, nothing else.
  std::stop_source stop;
  SweepOptions o;
  o.out_dir = tmp / "cut";
  o.plots = false;
  o.stop = stop.get_token();
  o.progress = [&](const SweepProgress& p) {
    if (p.done >= 3) stop.request_stop();
  };
  CountingRunner first(1);
  const SweepResult cut = run_sweep(spec, o, first);
  EXPECT_FALSE(cut.complete);
  EXPECT_FALSE(fs::exists(tmp / "cut" / "runs.csv"));
  ASSERT_TRUE(fs::exists(tmp / "cut" / "runs.csv.partial"));
  const std::size_t kept = cut.rows.size();
  EXPECT_GE(kept, 3u);
  EXPECT_LT(kept, 8u);

  // Resuming without --resume, or with another spec, is refused.
  SweepOptions again;
  again.out_dir = tmp / "cut";
  again.plots = false;
  CountingRunner refused(1);
  EXPECT_THROW(run_sweep(spec, again, refused), std::invalid_argument);
  again.resume = true;
  SweepSpec other = spec;
  other.seed = 2;
  try {
    run_sweep(other, again, refused);
    ADD_FAILURE() << "a resume with another spec ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("another sweep"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(refused.given.empty());

  CountingRunner second(2);
  const SweepResult resumed = run_sweep(spec, again, second);
  ASSERT_TRUE(resumed.complete);
  EXPECT_EQ(second.given.size(), 8u - kept);
  for (const SweepRow& r : cut.rows) EXPECT_FALSE(second.given.count(r.point.index));
  EXPECT_EQ(slurp(tmp / "cut" / "runs.csv"), slurp(tmp / "whole" / "runs.csv"));
  EXPECT_FALSE(fs::exists(tmp / "cut" / "runs.csv.partial"));
}

TEST(Sweep, ValuesOutsideThePluginsRangeAreRefusedBeforeAnythingRuns) {
  TempDir tmp("tracklab_sweep");
  struct Case {
    const char* grid;
    const char* message;
  };
  const Case cases[] = {
      {"controller.k3=0.5,1.5", "k3"},    // (0, 1) open: 1.5 is outside
      {"controller.k3=0.5,1", "k3"},      // the open end itself
      {"controller.k_q=0.1,0.2", "k_q"},  // lacr declares no k_q
      {"T=0.1,-0.1", "T"},
      {"wrold.floor_friction=0.5", "wrold"},  // not a scenario key
  };
  for (const Case& c : cases) {
    SweepSpec spec = small_spec();
    spec.grid.push_back(parse_grid(c.grid));
    CountingRunner runner(1);
    SweepOptions o;
    o.out_dir = tmp / "never";
    try {
      run_sweep(spec, o, runner);
      ADD_FAILURE() << c.grid << " was accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("run "), std::string::npos) << e.what();
    }
    EXPECT_TRUE(runner.given.empty()) << c.grid;
    EXPECT_FALSE(fs::exists(tmp / "never")) << c.grid;
  }
}

// R type 7, written out again here from its definition, for the check below.
double type7(const std::vector<double>& x, double p) {
  const double h = (x.size() - 1) * p;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, x.size() - 1);
  return x[lo] + (h - lo) * (x[hi] - x[lo]);
}

TEST(Sweep, SummaryMatchesStatisticsComputedFromRunsCsv) {
  TempDir tmp("tracklab_sweep");
  SweepSpec spec = small_spec();
  spec.samples = 5;  // 2 x 2 x 5 = 20 runs, 10 per controller
  const SweepResult r = sweep(spec, tmp / "s", 2);
  ASSERT_TRUE(r.complete);
  const auto runs = read_csv(tmp / "s" / "runs.csv");
  const auto summary = read_csv(tmp / "s" / "summary.csv");
  const auto& rh = runs[0];
  const auto& sh = summary[0];
  for (const std::string controller : {"lacr", "lacr-kinematic"})
    for (const std::string metric : {"ise.truth.e_x", "max_position_error.truth", "t_f"}) {
      std::vector<double> x;
      for (std::size_t i = 1; i < runs.size(); ++i)
        if (runs[i][column(rh, "controller")] == controller)
          x.push_back(std::stod(runs[i][column(rh, metric)]));
      ASSERT_EQ(x.size(), 10u);
      std::sort(x.begin(), x.end());
      double mean = 0;
      for (double v : x) mean += v;
      mean /= x.size();
      double ss = 0;
      for (double v : x) ss += (v - mean) * (v - mean);
      const double sd = std::sqrt(ss / (x.size() - 1));
      const std::vector<std::string>* row = nullptr;
      for (const auto& s : summary)
        if (s[column(sh, "controller")] == controller && s[column(sh, "metric")] == metric)
          row = &s;
      ASSERT_NE(row, nullptr) << controller << " " << metric;
      auto get = [&](const char* name) { return std::stod((*row)[column(sh, name)]); };
      // Ten numbers of similar size: rounding in a mean or a sum of squares stays within a few
      // ulps, so 1e-12 relative is tight yet safe.
      const double tol = 1e-12 * std::max(std::abs(mean), 1e-300);
      EXPECT_NEAR(get("mean"), mean, tol) << metric;
      EXPECT_NEAR(get("sd"), sd, 1e-10 * std::max(sd, 1e-300)) << metric;
      EXPECT_NEAR(get("median"), (x[4] + x[5]) / 2, tol) << metric;  // h = 4.5
      EXPECT_NEAR(get("p5"), type7(x, 0.05), tol) << metric;         // h = 0.45
      EXPECT_NEAR(get("p95"), type7(x, 0.95), tol) << metric;        // h = 8.55
      EXPECT_EQ(get("worst"), x.back()) << metric;
      EXPECT_EQ(get("failures"), 0);
      EXPECT_EQ(get("runs"), 10);
    }
  // Every run lasted the 4 s asked for: t_f is exactly 40 periods of 0.1 s.
  for (std::size_t i = 1; i < runs.size(); ++i)
    EXPECT_NEAR(std::stod(runs[i][column(rh, "t_f")]), 4.0, 1e-9);
}

TEST(Sweep, PairedDifferencesAgainstTheFirstControllerFromRunsCsv) {
  TempDir tmp("tracklab_sweep");
  SweepSpec spec = small_spec();
  spec.samples = 3;  // 2 x 2 x 3: 6 pairs, each the same gain and the same random floor
  const SweepResult r = sweep(spec, tmp / "s", 2);
  ASSERT_TRUE(r.complete);
  const auto runs = read_csv(tmp / "s" / "runs.csv");
  const auto& h = runs[0];
  const std::string metric = "max_position_error.truth";
  // Pairs by (gain, seed): the seed is the sample's, shared by both controllers.
  std::map<std::pair<std::string, std::string>, double> base, other;
  for (std::size_t i = 1; i < runs.size(); ++i) {
    auto& into = runs[i][column(h, "controller")] == "lacr" ? base : other;
    into[{runs[i][column(h, "controller.k_x")], runs[i][column(h, "seed")]}] =
        std::stod(runs[i][column(h, metric)]);
  }
  ASSERT_EQ(base.size(), 6u);
  std::vector<double> d;
  for (const auto& [key, v] : other) d.push_back(v - base.at(key));
  double mean = 0;
  for (double x : d) mean += x / 6;
  const SweepPaired* p = nullptr;
  for (const SweepPaired& q : r.paired)
    if (q.metric == metric) p = &q;
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->controller, "lacr-kinematic");
  EXPECT_EQ(p->baseline, "lacr");
  EXPECT_EQ(p->pairs, 6u);
  EXPECT_NEAR(p->mean_difference, mean, 1e-12 * std::max(std::abs(mean), 1e-300));
  EXPECT_LE(p->ci.lo, p->mean_difference);
  EXPECT_GE(p->ci.hi, p->mean_difference);
  EXPECT_EQ(p->test.p, wilcoxon_signed_rank(d).p);
  EXPECT_TRUE(fs::exists(tmp / "s" / "paired.csv"));
}

TEST(Sweep, RowsSurviveTheWireExactly) {
  SweepPoint p;
  p.index = 7;
  SweepRow row;
  row.point = p;
  row.status = "failed";
  row.error = "line one\nback\\slash, \"quoted\"";
  row.metrics = {{"a", 0.1 + 0.2}, {"b", 5e-324}, {"c", -1e300}};
  const SweepRow back = row_from_text(row_to_text(row), p);
  EXPECT_EQ(back.status, row.status);
  EXPECT_EQ(back.error, row.error);
  EXPECT_EQ(back.metrics, row.metrics);
  SweepPoint other;
  other.index = 8;
  EXPECT_THROW(row_from_text(row_to_text(row), other), std::runtime_error);
}

}  // namespace
}  // namespace tracklab::session
