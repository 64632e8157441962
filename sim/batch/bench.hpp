// `tracklab bench`: a suite of tasks (scenario, variations, samples) run for several controllers
// on the same robots and seeds, scored against a baseline and settled by paired statistics.
//
// A suite is a sweep with tasks: each (task, controller) pair is one sweep (run_sweep, into
// OUT/runs/<task>/<controller>/), so runs are paired (a sample's seed depends on the bench seed
// and the sample only), resumable and bit-identical whatever the job count, and run by the
// sweep's worker queue and worker processes.
//
// Suite file keys:
//   suite: NAME   version: N   (both required; written into bench.yaml and leaderboard.md)
//   defaults: sweep keys every task starts from (config, samples, set, random)
//   tasks: a list of {name: NAME, config, samples, set, random}: the sweep spec's keys
//     (sim/batch/sweep_spec.hpp), the task's own `set` after the defaults', its `random` axes
//     replacing the defaults' of the same key. No grid, controllers, seed or keep: the bench
//     gives those.
// Errors are std::runtime_error "FILE:LINE: KEY: what".
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <stop_token>
#include <string>
#include <vector>

#include "sim/batch/statistics.hpp"
#include "sim/batch/sweep.hpp"

namespace tracklab::session {

struct BenchTask {
  std::string name;  // [A-Za-z0-9_.-]+, unique in the suite: a folder name
  SweepSpec spec;    // config, samples, set, random; no controllers, seed 1, keep "none"
  bool operator==(const BenchTask&) const = default;
};

struct BenchSuite {
  std::string name;
  std::uint64_t version = 0;
  std::vector<BenchTask> tasks;
  bool operator==(const BenchSuite&) const = default;
};

BenchSuite load_bench_suite(const std::filesystem::path& file);
BenchSuite parse_bench_suite(std::string_view yaml, const std::string& name,
                             const std::filesystem::path& base_dir);

// One compared controller: a name of its own (`lacr@tuned`) for a plugin with fixed overrides.
struct BenchEntry {
  std::string name;              // as the leaderboard shows it; unique
  std::string controller;        // controller.name: a plugin name or path
  std::vector<std::string> set;  // "controller.k1=..." from its --params file; may be empty
  bool operator==(const BenchEntry&) const = default;
};

// "lacr" -> {lacr, lacr}; "lacr@tuned" -> {lacr@tuned, lacr}. Throws std::invalid_argument on
// an empty part.
BenchEntry parse_bench_entry(const std::string& text);

// The whole benchmark; bench.yaml holds it (with the suite written out in full), so a run is
// repeatable from that one file.
struct BenchSpec {
  BenchSuite suite;
  std::vector<BenchEntry> entries;  // at least one; the baseline among them
  std::string baseline;             // an entry's name; empty: the first
  std::uint64_t seed = 1;
  bool operator==(const BenchSpec&) const = default;
};

std::string to_yaml(const BenchSpec& spec);
BenchSpec load_bench_spec(const std::filesystem::path& file);  // reads what to_yaml wrote

// The metrics each run is judged on, derived from its sweep row (ground truth).
//   rms_position_error  m        max_position_error  m      rms_heading_error  rad
//   ise_position  m^2 (eq. 43, e_x + e_y)
//   ise_heading_rate  rad^2/s^2 (eq. 43's e_w)               effort_v  m^2/s^2   effort_w rad^2/s^2
//   rms_accel_v  m/s^2, rms_accel_w  rad/s^2 (RMS of the commanded accelerations, increments / T)
//   saturated_time  s (the command changed by the caps)
struct BenchMetric {
  const char* name;
  const char* unit;
};
const std::vector<BenchMetric>& bench_metrics();
// The metric the score, the tests and the ranking use.
inline constexpr const char* kScoreMetric = "rms_position_error";

// A failed run's ratio to the baseline in the score (and the inverse when only the baseline
// failed): a failure counts as ten times the baseline's error.
inline constexpr double kFailureRatio = 10;

// One run of one entry on one task.
struct BenchRun {
  std::string task, entry;
  std::size_t sample = 0;
  std::uint64_t seed = 0;
  std::string status, error;              // the sweep row's
  std::map<std::string, double> metrics;  // bench_metrics(), complete runs only
};

// An entry against another on one task, over the paired samples.
struct PairedComparison {
  std::string task, entry, against;
  std::size_t pairs = 0, failures = 0, against_failures = 0;
  double mean_difference = 0;  // of kScoreMetric over pairs where both completed, m
  Interval difference_ci;      // bootstrap, 95 %
  double score = 1;            // geometric mean ratio of kScoreMetric, failures as kFailureRatio
  Interval score_ci;           // bootstrap of the mean log ratio, exponentiated
  SignedRankTest test;         // on the differences, a failure as +inf
  double p_holm = 1;           // Holm-adjusted across the tasks, per pair of entries
  // -1: the entry is significantly better (lower), +1: worse, 0: no significant difference.
  int verdict = 0;
};

struct LeaderboardRow {
  std::string entry;
  std::size_t rank = 1;  // shared by entries not significantly different from the one above
  double score = 1;      // geometric mean over tasks of the task scores vs the baseline
  Interval score_ci;     // stratified bootstrap over the tasks' runs
  std::size_t runs = 0, failures = 0;
  std::size_t better = 0, worse = 0;  // tasks significantly better / worse than the baseline
};

struct BenchResult {
  std::vector<BenchRun> runs;
  std::vector<PairedComparison> comparisons;  // every ordered pair of entries, every task
  std::vector<LeaderboardRow> leaderboard;    // best first
  std::string verdict;                        // one sentence
  std::vector<std::string> files;
  bool complete = false;
  double stats_seconds = 0;  // wall time spent on the statistics (never written to a file)
};

struct BenchOptions {
  std::filesystem::path out_dir;
  bool resume = false;
  bool plots = true;
  std::stop_token stop;
  std::function<void(const SweepProgress&)> progress;  // over the whole suite
  double run_timeout = 0;
  double level = 0.05;  // family-wise significance level of the tests
};

// Validates the spec (entries, baseline, every task's points) before any run, writes bench.yaml,
// runs every (task, entry) sweep, then writes runs.csv, leaderboard.csv, leaderboard.md and the
// figures. Resume: bench.yaml must equal the spec; finished sweeps are kept, unfinished resumed.
BenchResult run_bench(const BenchSpec& spec, const BenchOptions& options, PointRunner& runner);

// The statistics alone, on runs already made (run_bench's second half; tests call it directly).
void analyse_bench(const BenchSpec& spec, BenchResult& result, double level = 0.05);

// The leaderboard as a Markdown table, and the per-task table of one metric's means.
std::string leaderboard_markdown(const BenchSpec& spec, const BenchResult& result);

}  // namespace tracklab::session
