// tracklab tune: a controller's gains searched with NLopt for the least weighted sum of metrics,
// over scenarios and random robots, each evaluation a batch on the sweep's workers and ranks.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>

#include "sim/batch/tune.hpp"
#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/cli/workers.hpp"
#include "sim/core/format.hpp"
#include "sim/session/params_file.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

struct TuneArgs {
  std::string config, controller, params, objective, scenarios, robust, aggregate = "mean";
  std::string algorithm = "default", out, models, start;
  std::vector<std::string> set;
  double duration = 0;
  std::size_t samples = 0, budget = 40;
  std::uint64_t seed = 1;
  unsigned jobs = 0;
  bool no_plots = false, has_samples = false;
};

TuneSpec spec_from(const TuneArgs& a) {
  TuneSpec spec;
  if (!a.config.empty()) spec.scenarios.push_back(a.config);
  for (const std::string& s : split(a.scenarios, ','))
    if (!s.empty()) spec.scenarios.push_back(s);
  if (spec.scenarios.empty())
    throw std::invalid_argument("tune: give --config S.yaml and/or --scenarios a.yaml,b.yaml");
  spec.controller = a.controller;
  for (const std::string& p : split(a.params, ','))
    if (!p.empty()) spec.params.push_back(p);
  spec.objective = a.objective;
  if (!a.robust.empty()) {
    const SweepSpec robust = load_sweep_spec(a.robust);
    spec.random = robust.random;
    spec.samples = robust.samples;
  }
  if (a.has_samples) spec.samples = a.samples;
  if (a.aggregate == "mean")
    spec.aggregate = Aggregate::mean;
  else if (a.aggregate == "max")
    spec.aggregate = Aggregate::max;
  else
    throw std::invalid_argument("--aggregate " + a.aggregate + ": expected mean or max");
  spec.algorithm = a.algorithm;
  spec.budget = a.budget;
  spec.seed = a.seed;
  if (std::isnan(a.duration)) throw std::invalid_argument("--duration: expected seconds");
  if (a.duration > 0) spec.set.push_back(set_number("duration", a.duration));
  if (!a.start.empty()) {  // a params file: its gains are the start, the rest fixed
    const ParamsFile start = load_params_file(a.start);
    check_params_controller(start, a.controller);
    const auto o = params_overrides(start);
    spec.set.insert(spec.set.end(), o.begin(), o.end());
  }
  spec.set.insert(spec.set.end(), a.set.begin(), a.set.end());
  return spec;
}

int tune_command(const TuneArgs& a) {
  const Interrupts interrupts;
  Workers workers("tune", a.jobs, interrupts.token());
  if (!workers.runner()) return 0;  // a rank > 0 has served its share
  const TuneSpec spec = spec_from(a);
  TuneOptions options;
  options.out_dir = a.out;
  options.plots = !a.no_plots;
  if (!a.models.empty()) options.models = a.models;
  options.stop = interrupts.token();
  ProgressBar bar("tune", true, "evaluations");
  options.progress = [&](const Evaluation& e, const Evaluation& best) {
    char detail[96];
    std::snprintf(detail, sizeof detail, "best %.6g (evaluation %zu)", best.objective, best.index);
    bar.update(static_cast<double>(e.index + 1), static_cast<double>(spec.budget), detail);
  };
  const TuneResult r = tune(spec, options, *workers.runner());
  std::printf("%s: %s, %zu evaluations of %zu scenario(s) x %zu sample(s), %s\n",
              spec.controller.c_str(), r.algorithm.c_str(), r.history.size(), spec.scenarios.size(),
              spec.samples, spec.aggregate == Aggregate::mean ? "mean" : "worst case");
  std::printf("objective: %s\n", r.objective.text.c_str());
  std::fputs(format_tune_comparison(r).c_str(), stdout);
  std::size_t failed = 0;
  for (const Evaluation& e : r.history) failed += e.status != "complete";
  if (failed)
    std::printf("%zu evaluation(s) failed and were penalised (first: %s)\n", failed,
                [&] {
                  for (const Evaluation& e : r.history)
                    if (e.status != "complete") return e.error;
                  return std::string();
                }()
                    .c_str());
  for (const std::string& f : r.files) std::printf("  %s\n", f.c_str());
  if (r.interrupted) {
    // Only a file that was written is named: stopped before its first evaluation, tune has none.
    if (r.history.empty())
      std::fprintf(stderr,
                   "tracklab: tune interrupted before its first evaluation; nothing was "
                   "written\n");
    else
      std::fprintf(stderr,
                   "tracklab: tune interrupted after %zu evaluations; %s/tuned.yaml holds "
                   "the best so far\n",
                   r.history.size(), a.out.c_str());
    return 130;
  }
  return 0;
}

}  // namespace

void add_tune_command(CLI::App& app) {
  auto a = std::make_shared<TuneArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tune", "Search a controller's gains (NLopt) for the least weighted sum of metrics");
  cmd->add_option("--config", a->config, "Scenario YAML to tune on")->check(CLI::ExistingFile);
  cmd->add_option("--controller", a->controller, "Controller plugin name or path")->required();
  cmd->add_option("--params", a->params, "Parameters to tune, comma-separated: k_x,k_theta,k1")
      ->required();
  cmd->add_option("--objective", a->objective,
                  "Weighted sum of metrics.json fields: 'ise.truth.e_x + 0.1*ise.truth.e_w'")
      ->required();
  cmd->add_option("--scenarios", a->scenarios, "More scenario YAMLs, comma-separated");
  cmd->add_option("--robust", a->robust,
                  "Sweep spec whose random: and samples: give the random robots of each "
                  "evaluation")
      ->check(CLI::ExistingFile);
  cmd->add_option("--samples", a->samples, "Random robots per scenario (over --robust's)")
      ->each([a](const std::string&) { a->has_samples = true; });
  cmd->add_option("--aggregate", a->aggregate, "mean | max: over scenarios and samples")
      ->capture_default_str();
  std::string algorithms;
  for (const auto& [name, help] : tune_algorithms()) algorithms += "\n  " + name + ": " + help;
  cmd->add_option("--algorithm", a->algorithm, "NLopt method:" + algorithms)->capture_default_str();
  cmd->add_option("--budget", a->budget, "Evaluations, the defaults' included")
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of the random robots and stochastic methods")
      ->capture_default_str();
  cmd->add_option("--jobs,-j", a->jobs, "Worker threads (per MPI rank); 0: one per core");
  cmd->add_option("--duration", a->duration, "Seconds per run (default: one lap)")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--start", a->start, "A tuned.yaml to start from (its values become the start)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", a->set, "Override a scenario key in every run: a.b=value");
  cmd->add_option("--models", a->models, "FOPDT models YAML written by `tracklab identify`")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-plots", a->no_plots, "Do not draw the convergence figure");
  cmd->add_option("--out", a->out, "Output folder: tuned.yaml, history.csv, convergence.png")
      ->required();
  cmd->callback([a] {
    const int rc = tune_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
