// The benchmark on the Bullet robot with the quick suite cut to 3 s runs: one controller under
// two names is no different on any task, the same controller with its kinematic gains halved
// ranks below it with a significant difference on every task, a controller that throws is
// counted and ranks last, and a resume runs nothing and writes the same files. Also the suite
// parser's refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "sim/batch/bench.hpp"
#include "tests/support/files.hpp"
#include "tests/support/temp_dir.hpp"

namespace tracklab::session {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using tracklab::test::slurp;

const std::string kFaulty =
    std::string(TRACKLAB_BINARY_DIR) + "/tests/controllers/plugins/libtracklab_faulty.so";

BenchSuite quick_suite() {
  BenchSuite suite =
      load_bench_suite(fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / "bench" / "quick.yaml");
  for (BenchTask& t : suite.tasks)
    for (std::string& s : t.spec.set)
      if (s.starts_with("duration=")) s = "duration=3";
  return suite;
}

class CountingRunner : public PointRunner {
 public:
  void run(const SweepSpec& spec, const std::vector<SweepPoint>& points,
           const PointOptions& options, const std::function<void(const SweepRow&)>& done) override {
    given += points.size();
    inner_->run(spec, points, options, done);
  }
  std::size_t given = 0;

 private:
  std::unique_ptr<PointRunner> inner_ = make_thread_runner(2);
};

const PairedComparison& find(const BenchResult& r, const std::string& task, const std::string& a,
                             const std::string& b) {
  for (const PairedComparison& c : r.comparisons)
    if (c.task == task && c.entry == a && c.against == b) return c;
  throw std::runtime_error("no comparison " + task + " " + a + " " + b);
}

const LeaderboardRow& row_of(const BenchResult& r, const std::string& entry) {
  for (const LeaderboardRow& row : r.leaderboard)
    if (row.entry == entry) return row;
  throw std::runtime_error("no leaderboard row " + entry);
}

TEST(Bench, SameControllerTiesHalvedGainsLoseFailuresCount) {
  TempDir tmp("bench");
  BenchSpec spec;
  spec.suite = quick_suite();
  // "Halved gains": the kinematic law keeps k of the error each period (0.9: removes 10 %);
  // halving what it removes (5 %) is k = 0.95.
  spec.entries = {parse_bench_entry("lacr@a"),
                  parse_bench_entry("lacr@b"),
                  {"lacr@half",
                   "lacr",
                   {"controller.k_x=0.95", "controller.k_y=0.95", "controller.k_theta=0.95"}},
                  {"faulty", kFaulty, {"controller.mode=throw"}}};
  spec.seed = 3;
  BenchOptions options;
  options.out_dir = tmp.path() / "b";
  options.plots = false;
  CountingRunner runner;
  const BenchResult r = run_bench(spec, options, runner);
  ASSERT_TRUE(r.complete);
  const std::size_t per_entry = 2 * 8;
  ASSERT_EQ(r.runs.size(), 4 * per_entry);
  EXPECT_EQ(runner.given, 4 * per_entry);

  for (const BenchTask& task : spec.suite.tasks) {
    // Two names, one controller: the same runs bit for bit, so no difference at all.
    const PairedComparison& same = find(r, task.name, "lacr@b", "lacr@a");
    EXPECT_EQ(same.pairs, 8u);
    EXPECT_EQ(same.test.n, 0u);
    EXPECT_EQ(same.verdict, 0) << task.name;
    EXPECT_EQ(same.score, 1);
    // Halved gains: worse on every one of the 8 robots of every task.
    const PairedComparison& half = find(r, task.name, "lacr@half", "lacr@a");
    EXPECT_EQ(half.verdict, 1) << task.name << ": p " << half.test.p << " holm " << half.p_holm;
    EXPECT_GT(half.score, 1);
    EXPECT_GT(half.difference_ci.lo, 0);
    // The failing controller: every run counted as a failure, as +inf against lacr.
    const PairedComparison& bad = find(r, task.name, "faulty", "lacr@a");
    EXPECT_EQ(bad.failures, 8u);
    EXPECT_EQ(bad.verdict, 1);
    EXPECT_DOUBLE_EQ(bad.score, kFailureRatio);
  }
  ASSERT_EQ(r.leaderboard.size(), 4u);
  EXPECT_EQ(row_of(r, "lacr@a").rank, 1u);
  EXPECT_EQ(row_of(r, "lacr@b").rank, 1u);
  EXPECT_EQ(row_of(r, "lacr@half").rank, 3u);
  EXPECT_EQ(row_of(r, "faulty").rank, 4u);
  EXPECT_EQ(row_of(r, "faulty").failures, per_entry);
  EXPECT_EQ(row_of(r, "faulty").runs, per_entry);
  EXPECT_EQ(row_of(r, "lacr@half").worse, 2u);
  EXPECT_GT(row_of(r, "lacr@half").score_ci.lo, 1);
  EXPECT_NE(r.verdict.find("ranks first (shared with lacr@b"), std::string::npos) << r.verdict;
  EXPECT_NE(r.verdict.find("beats lacr@half on 2 of 2 tasks"), std::string::npos) << r.verdict;

  // Resumed: nothing left to run, the same files byte for byte.
  const std::string runs = slurp(options.out_dir / "runs.csv"),
                    board = slurp(options.out_dir / "leaderboard.md");
  BenchOptions again = options;
  again.resume = true;
  CountingRunner second;
  const BenchResult r2 = run_bench(spec, again, second);
  ASSERT_TRUE(r2.complete);
  EXPECT_EQ(second.given, 0u);
  EXPECT_EQ(slurp(options.out_dir / "runs.csv"), runs);
  EXPECT_EQ(slurp(options.out_dir / "leaderboard.md"), board);
  // Without --resume the folder is refused; with another seed, --resume is.
  EXPECT_THROW(run_bench(spec, options, second), std::invalid_argument);
  BenchSpec other = spec;
  other.seed = 4;
  EXPECT_THROW(run_bench(other, again, second), std::invalid_argument);
  // bench.yaml reads back as the same benchmark.
  EXPECT_EQ(to_yaml(load_bench_spec(options.out_dir / "bench.yaml")), to_yaml(spec));
}

TEST(BenchSuite, RefusesWhatATaskCannotSay) {
  const auto error = [](const std::string& yaml) {
    try {
      parse_bench_suite(yaml, "s.yaml", ".");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  const std::string head = "suite: t\nversion: 1\n";  // lines 1-2; "tasks:" is line 3
  EXPECT_EQ(error("version: 1\ntasks: [{name: a}]\n"), "s.yaml: suite: missing (the suite's name)");
  EXPECT_NE(error(head + "tasks:\n  - name: a\n    grid: {controller.k1: \"0.1,0.2\"}\n")
                .find("s.yaml:5: tasks[0].grid: not a task key"),
            std::string::npos);
  EXPECT_NE(error(head + "tasks:\n  - name: a\n  - name: a\n")
                .find("s.yaml:5: tasks[1].name: duplicate task (first at s.yaml:4)"),
            std::string::npos);
  EXPECT_NE(error(head + "tasks:\n  - name: a\n    samples: 0\n").find("s.yaml:5: samples"),
            std::string::npos);
  EXPECT_NE(error(head + "tasks:\n  - name: a/b\n").find("tasks[0].name"), std::string::npos);
  EXPECT_NE(error(head + "colour: red\ntasks: [{name: a}]\n").find("s.yaml:3: colour: unknown key"),
            std::string::npos);
  // Defaults under the task's own: samples replaced, set appended, random merged by key.
  const BenchSuite s =
      parse_bench_suite(head +
                            "defaults:\n  samples: 3\n  set: [duration=2]\n"
                            "  random: {world.floor_friction: \"uniform(0.5,1)\"}\n"
                            "tasks:\n  - name: a\n  - name: b\n    samples: 5\n"
                            "    set: [T=0.05]\n"
                            "    random: {world.floor_friction: \"uniform(0.2,0.3)\"}\n",
                        "s.yaml", ".");
  ASSERT_EQ(s.tasks.size(), 2u);
  EXPECT_EQ(s.tasks[0].spec.samples, 3u);
  EXPECT_EQ(s.tasks[1].spec.samples, 5u);
  EXPECT_EQ(s.tasks[1].spec.set, (std::vector<std::string>{"duration=2", "T=0.05"}));
  ASSERT_EQ(s.tasks[1].spec.random.size(), 1u);
  EXPECT_EQ(s.tasks[1].spec.random[0].a, 0.2);
}

TEST(BenchSuite, ShippedSuitesLoad) {
  const BenchSuite standard =
      load_bench_suite(fs::path(TRACKLAB_SOURCE_DIR) / "worlds" / "bench" / "standard.yaml");
  EXPECT_EQ(standard.name, "standard");
  EXPECT_EQ(standard.version, 1u);
  EXPECT_EQ(standard.tasks.size(), 21u);
  // Every task of the standard suite is a valid sweep for a built-in controller.
  for (const BenchTask& t : standard.tasks) {
    SweepSpec s = t.spec;
    s.controllers = {"lacr"};
    EXPECT_NO_THROW(check_sweep(s)) << t.name;
  }
}

}  // namespace
}  // namespace tracklab::session
