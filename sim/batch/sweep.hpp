// Batch experiments as plain functions over a spec (cf. Drake's MonteCarloSimulation): one run of
// a sweep point, the same over many points on threads or elsewhere, and the whole sweep with its
// outputs (runs.csv, summary.csv, sweep.yaml, figures) that loses nothing when interrupted.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <vector>

#include "sim/batch/statistics.hpp"
#include "sim/batch/sweep_spec.hpp"
#include "sim/experiment/metrics.hpp"

namespace tracklab::session {

// metrics.json flattened: "ise.truth.e_x" -> value, every number of the file, sorted by name.
std::map<std::string, double> flatten_metrics(const Metrics& metrics);

// The status of a run whose files could not be written (a full disk): never a row; the sweep
// stops with the error instead, and a resume runs it again.
inline constexpr const char* kOutputLost = "output_lost";

// What one run of a sweep gave: a row of runs.csv.
struct SweepRow {
  SweepPoint point;
  std::string status;  // "complete", "failed" (controller or backend error, diverged robot)
  std::string error;   // empty unless failed
  std::map<std::string, double> metrics;  // flatten_metrics(); empty when the run never started
};

// How one point is run, the same on every worker and rank.
struct PointOptions {
  std::optional<std::filesystem::path> models;  // `tracklab identify` YAML, as for run
  // When set (and keep is not "none"), a run writes log.csv, metrics.json, run.yaml into
  // runs_dir/<index>.running, renamed to runs_dir/<index> if kept, else deleted.
  std::filesystem::path runs_dir;
  std::string keep = "none";  // which runs keep their folder: all | failed | none
  // A complete run whose robot got farther than this from its reference at some period (ground
  // truth when there is one) is "failed" as diverged. On the paper's 4 m square (diagonal
  // 5.7 m) stable lacr gains stay within 0.6 m and a limit-cycling pair within 2 m, while
  // k3/k4 = 0.9/0.7 loses the course at 6.2 m; 5 m sits between.
  double diverged_position_error = 5;  // m
  std::stop_token stop;                // ends the run early; its row is then not reported
  // Wall-clock seconds a run may take in its worker process; 0: no limit. A run past it is
  // killed and is a failed row saying so.
  double run_timeout = 0;
  // When set, points run in worker processes started as this command line (the `tracklab`
  // binary with its hidden `sweep-worker` command) and served by serve_point_process(), one per
  // worker thread, kept from point to point and started again when one dies: a crash, exit(),
  // abort or out-of-memory kill in one run is that run's failed row naming the signal or exit
  // code, and a run that never returns can be killed.
  // Empty: in this process (a library caller, the Python module).
  std::vector<std::string> worker;
};

// Loads spec.config with overrides(spec, point), prepares and executes the run. Never throws:
// a bad value or a failing run is a row with status "failed" and the error; a run ended by
// `stop` has status "interrupted" (runners drop those rows).
SweepRow run_point(const SweepSpec& spec, const SweepPoint& point, const PointOptions& options);

// The worker process's side of PointOptions::worker: reads a job and a point at a time from `fd`
// (a socket), runs the point here and writes its row back, until the socket closes. Returns the
// exit code.
int serve_point_process(int fd);

// A job (the spec and the options its points run with) and a point as text and back, exact, to
// hand them to another process (an MPI rank, a worker process). The stop token stays behind.
std::string job_to_text(const SweepSpec& spec, const PointOptions& options);
void job_from_text(const std::string& text, SweepSpec& spec, PointOptions& options);
// A point with its position in the sender's list first; point_from_text returns the position.
std::string point_to_text(std::size_t position, const SweepPoint& point);
std::size_t point_from_text(const std::string& text, SweepPoint& point);

// Runs `points` and calls `done` once per finished point, always from the calling thread, in
// completion order. Implementations: threads on this machine, ranks over MPI. A stop request ends
// the work early; unfinished points are not reported.
class PointRunner {
 public:
  virtual ~PointRunner() = default;
  virtual void run(const SweepSpec& spec, const std::vector<SweepPoint>& points,
                   const PointOptions& options,
                   const std::function<void(const SweepRow&)>& done) = 0;
};

// `jobs` worker threads (0: one per core), each with its own backend and controller instance;
// with `worker` (PointOptions::worker), each thread runs its points in worker processes.
std::unique_ptr<PointRunner> make_thread_runner(unsigned jobs,
                                                std::vector<std::string> worker = {});

// What the thread runner does, for other runners that also use this machine's cores (MPI's
// rank 0): workers pull points from a shared counter, `done` runs on the calling thread. If
// `done` throws, no new point starts, the running ones finish, and the exception is rethrown.
void run_on_threads(unsigned jobs, const SweepSpec& spec, const std::vector<SweepPoint>& points,
                    const PointOptions& options, const std::function<void(const SweepRow&)>& done);

// A row as text and back, exact (numbers in shortest round-trip form), to send it between
// processes; the receiver gives the row its point back (the text holds only its index, checked).
std::string row_to_text(const SweepRow& row);
SweepRow row_from_text(const std::string& text, const SweepPoint& point);

// Progress of a sweep, for a bar or a log line.
struct SweepProgress {
  std::size_t done = 0, total = 0, failed = 0;
  double elapsed_s = 0;  // wall clock, for the estimate only; never in the results
};

struct SweepOptions {
  std::filesystem::path out_dir;  // runs.csv, summary.csv, sweep.yaml, figures, runs/<index>/
  bool resume = false;            // run only what runs.csv(.partial) does not hold yet
  bool plots = true;
  std::optional<std::filesystem::path> models;
  std::stop_token stop;
  std::function<void(const SweepProgress&)> progress;
  double run_timeout = 0;  // PointOptions::run_timeout
};

// Per controller, every metric summarised over its complete runs; failures counted per metric.
struct SweepSummary {
  std::string controller;
  std::size_t runs = 0, failures = 0;
  std::map<std::string, Summary> metrics;
};

// One controller against the sweep's first on one metric, over the runs that met the same grid
// point and sample (the same robot): the paired difference (controller - baseline).
struct SweepPaired {
  std::string controller, baseline, metric;
  std::size_t pairs = 0;       // points both ran
  std::size_t failures = 0;    // of those, where either failed (a failure is +-inf in the test)
  double mean_difference = 0;  // over pairs where both completed
  Interval ci;                 // 95 % bootstrap of that mean, seeded from the sweep's seed
  SignedRankTest test;         // Wilcoxon signed-rank on every pair
};

struct SweepResult {
  std::vector<SweepRow> rows;  // sorted by index
  std::vector<SweepSummary> summary;
  std::vector<SweepPaired> paired;  // with several controllers: each against the first
  std::vector<std::string> files;   // what was written
  bool complete = false;            // every point ran (none missing after a stop)
};

// The spec as run_sweep runs it and writes it to sweep.yaml: validated, config made absolute,
// controllers filled in with the config's own when none was given. Throws std::invalid_argument.
SweepSpec resolve_spec(const SweepSpec& spec);

// What run_sweep refuses before any run, alone: resolve_spec and every point's scenario and
// controller parameters. Throws std::invalid_argument naming the point.
void check_sweep(const SweepSpec& spec);

// The whole sweep on resolve_spec(spec): refuses a bad spec before any run (every point's scenario
// is loaded and its controller parameters checked), writes sweep.yaml first, appends each row to
// runs.csv.partial as it arrives, then writes runs.csv sorted by index (byte-identical whatever the
// runner or its job count), summary.csv and the figures. Without `resume` it refuses a folder that
// already holds a sweep; with it, sweep.yaml there must equal the resolved spec. Stopped early, it
// returns with complete = false and runs.csv.partial kept for a resume.
SweepResult run_sweep(const SweepSpec& spec, const SweepOptions& options, PointRunner& runner);

// The metrics the printed table and the distribution figure show: ise e_x, e_y, e_v, e_w and the
// maximum position error, against ground truth when the runs have it.
std::vector<std::string> headline_metrics(const std::vector<SweepSummary>& summary);

// The paired differences of `metrics` for every controller after the first against the first.
std::vector<SweepPaired> paired_differences(const SweepSpec& spec,
                                            const std::vector<SweepRow>& rows,
                                            const std::vector<std::string>& metrics);

// Their table as printed beside the summary.
std::string format_paired(const std::vector<SweepPaired>& paired);

// The printed table: per controller, each metric's mean, sd, median, p5, p95, worst, failures.
std::string format_summary(const std::vector<SweepSummary>& summary,
                           const std::vector<std::string>& metrics);

}  // namespace tracklab::session
