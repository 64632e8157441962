// `tracklab tune`: a controller's gains searched with NLopt for the least value of a
// weighted sum of metrics, over one or more scenarios and a robustness sample of random robots.
// Each evaluation is one batch of sweep points (scenarios x samples) run through a PointRunner,
// so it uses the sweep's workers and ranks; the samples are drawn once (common random numbers),
// so the optimiser sees a deterministic function of the gains.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include "sim/batch/sweep.hpp"

namespace tracklab::session {

// weight x one flatten_metrics() column.
struct ObjectiveTerm {
  double weight = 1;
  std::string metric;
  bool operator==(const ObjectiveTerm&) const = default;
};

// A weighted sum of metrics, e.g. "ise.truth.e_x + ise.truth.e_y + 0.1*ise.truth.e_w".
struct Objective {
  std::string text;
  std::vector<ObjectiveTerm> terms;
};

// Terms separated by + or -, each `[number *] name`; throws std::invalid_argument "--objective
// EXPR: what". Names are not checked here (check_objective does).
Objective parse_objective(std::string_view text);

// The names an objective may use: every column flatten_metrics() gives a simulated run.
std::vector<std::string> objective_metrics();

// Throws std::invalid_argument naming the first unknown metric and listing the valid ones.
void check_objective(const Objective& objective);

// sum of weight x metrics[name]; NaN when a name is missing.
double evaluate(const Objective& objective, const std::map<std::string, double>& metrics);

// How the points of one evaluation combine into its objective.
enum class Aggregate { mean, max };

// What to tune, on what, how hard.
struct TuneSpec {
  std::vector<std::filesystem::path> scenarios;  // at least one; an empty path: the defaults
  std::vector<std::string> set;     // fixed overrides applied to every scenario (--params, --set)
  std::string controller;           // plugin name or path
  std::vector<std::string> params;  // the numeric parameters to tune
  std::string objective;            // parse_objective()'s EXPR
  std::vector<RandomAxis> random;   // robustness draws, as in a sweep spec
  std::size_t samples = 1;          // draws per scenario (1 and no random axes: the nominal robot)
  std::uint64_t seed = 1;           // the draws' and the stochastic algorithms' only seed
  Aggregate aggregate = Aggregate::mean;
  std::string algorithm = "default";  // tune_algorithms()
  std::size_t budget = 40;            // evaluations, the start point included
};

// Algorithm names with a one-line description each; "default" is listed first.
std::vector<std::pair<std::string, std::string>> tune_algorithms();

// One evaluation: a row of history.csv.
struct Evaluation {
  std::size_t index = 0;       // 0 is the start point (the plugin's defaults)
  std::vector<double> values;  // one per TuneSpec::params
  double objective = 0;        // what the optimiser saw: the aggregate, or the penalty
  std::string status;          // "complete" or "failed"
  std::string error;           // the first failed point's error
  std::vector<double> terms;   // each term's mean (mean) or the worst point's terms (max)
};

// A parameter being tuned and the box it is searched in.
struct TunedParam {
  std::string name;
  double start = 0, lo = 0, hi = 0;  // default; the declared range, open ends nudged inward
};

struct TuneResult {
  std::vector<TunedParam> params;
  Objective objective;
  std::vector<Evaluation> history;  // in evaluation order
  std::size_t best = 0;             // index into history of the least complete objective
  bool interrupted = false;         // stopped by a stop request before the budget was spent
  std::string algorithm;            // the resolved name, e.g. "direct-l+bobyqa"
  std::vector<std::string> files;   // written into the output folder
};

struct TuneOptions {
  std::filesystem::path out_dir;  // tuned.yaml, history.csv, convergence.{png,svg}
  bool plots = true;
  std::optional<std::filesystem::path> models;  // `tracklab identify` YAML, as for run
  std::stop_token stop;
  std::function<void(const Evaluation&, const Evaluation& best)> progress;  // after each one
};

// A failed or diverged evaluation's objective: 10x the worst complete one seen so far (so the
// optimiser steers away from it without the scale of the function being lost), or 1e6 when
// none has completed yet.
double failure_penalty(const std::vector<Evaluation>& history);

// Checks everything before any run (scenarios load, parameters exist and are numeric, the
// objective's names, the algorithm, budget >= 1), evaluates the start point, searches, and
// writes tuned.yaml (best so far, marked interrupted after a stop), history.csv and the figure.
// Throws std::invalid_argument / std::runtime_error on bad input.
TuneResult tune(const TuneSpec& spec, const TuneOptions& options, PointRunner& runner);

// tuned.yaml's text: controller.name and each tuned controller.<param> (shortest round-trip
// numbers), then a `tune:` map that --params reads past.
std::string tuned_yaml(const TuneSpec& spec, const TuneResult& result);

// The printed comparison: the objective and its terms at the default gains and the tuned ones.
std::string format_tune_comparison(const TuneResult& result);

}  // namespace tracklab::session
