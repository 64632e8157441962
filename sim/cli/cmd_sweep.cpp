// tracklab sweep: many runs of one scenario over a grid of values and random draws, on every
// core, and over MPI ranks when started by mpirun or srun.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/batch/sweep.hpp"
#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/cli/workers.hpp"
#include "sim/core/format.hpp"
#include "sim/session/params_file.hpp"
#include "sim/session/report.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

namespace fs = std::filesystem;

struct SweepArgs {
  std::string config, spec_file, controllers, keep, models, out;
  std::vector<std::string> grid, random, set, params;
  std::size_t samples = 0;
  std::uint64_t seed = 0;
  unsigned jobs = 0;
  double run_timeout = 0;  // s of wall clock per run; 0: none
  bool resume = false, no_plots = false;
  // Which of the flags were given: over a spec file, only those override it.
  bool has_samples = false, has_seed = false;
};

// An axis from a flag replaces the spec file's axis of the same key, else is added.
template <class Axis>
void put_axis(std::vector<Axis>& axes, Axis axis) {
  for (Axis& a : axes)
    if (a.key == axis.key) {
      a = std::move(axis);
      return;
    }
  axes.push_back(std::move(axis));
}

SweepSpec spec_from(const SweepArgs& a) {
  SweepSpec spec;
  if (!a.spec_file.empty()) spec = load_sweep_spec(a.spec_file);
  if (!a.config.empty()) spec.config = a.config;
  if (!a.controllers.empty()) {
    spec.controllers.clear();
    for (const std::string& c : split(a.controllers, ','))
      if (!c.empty()) spec.controllers.push_back(c);
  }
  for (const std::string& g : a.grid) put_axis(spec.grid, parse_grid(g));
  for (const std::string& r : a.random) put_axis(spec.random, parse_random(r));
  if (a.has_samples) spec.samples = a.samples;
  if (a.has_seed) spec.seed = a.seed;
  if (!a.keep.empty()) spec.keep = a.keep;
  // Gains in a file belong to one controller: a sweep of several could not give each its own
  // through the shared `set`, so --params asks for a sweep of that controller alone.
  for (const std::string& f : a.params) {
    const ParamsFile p = load_params_file(f);
    if (spec.controllers.size() > 1)
      throw std::invalid_argument("--params " + f +
                                  ": gains for one controller; sweep it alone (--controllers " +
                                  p.controller + ")");
    if (spec.controllers.empty()) spec.controllers.push_back(p.controller);
    check_params_controller(p, spec.controllers.front());
    const auto o = params_overrides(p);
    spec.set.insert(spec.set.end(), o.begin(), o.end());
  }
  spec.set.insert(spec.set.end(), a.set.begin(), a.set.end());
  if (a.spec_file.empty() && spec.config.empty())
    throw std::invalid_argument("sweep: give --config S.yaml (the scenario) or --spec sweep.yaml");
  return spec;
}

int sweep_command(const SweepArgs& a) {
  const Interrupts interrupts;
  Workers workers("sweep", a.jobs, interrupts.token());
  if (!workers.runner()) return 0;  // a rank > 0 has served its share
  SweepSpec spec = spec_from(a);

  SweepOptions options;
  options.out_dir = a.out;
  options.resume = a.resume;
  options.plots = !a.no_plots;
  if (!a.models.empty()) options.models = a.models;
  options.stop = interrupts.token();
  options.run_timeout = a.run_timeout;
  ProgressBar bar("sweep", true, "runs");
  std::size_t first_done = 0;
  bool started = false;
  options.progress = [&](const SweepProgress& p) {
    if (!started) {
      first_done = p.done, started = true;
      if (a.resume) {
        std::printf("resuming: %zu of %zu runs done, %zu to run\n", p.done, p.total,
                    p.total - p.done);
        std::fflush(stdout);
      }
    }
    std::string detail = std::to_string(p.failed) + " failed";
    const std::size_t ran = p.done - first_done;
    if (ran > 0 && p.done < p.total)
      detail += ", " + clock_text(p.elapsed_s / double(ran) * double(p.total - p.done)) + " left";
    bar.update(double(p.done), double(p.total), detail);
  };
  OutputFolder folder(a.out);  // through the report page, written last
  const SweepResult result = run_sweep(spec, options, *workers.runner());
  workers.finish();  // releases the other ranks before the summary is printed

  if (!result.complete) {
    std::fprintf(stderr,
                 "tracklab: sweep interrupted with %zu of its runs done; they are kept in "
                 "%s/runs.csv.partial.\n  `tracklab sweep --spec %s/sweep.yaml --resume --out %s` "
                 "runs the rest\n",
                 result.rows.size(), a.out.c_str(), a.out.c_str(), a.out.c_str());
    return 130;
  }
  std::size_t failed = 0;
  for (const SweepRow& r : result.rows) failed += r.status != "complete";
  std::fputs(format_summary(result.summary, headline_metrics(result.summary)).c_str(), stdout);
  std::fputs(format_paired(result.paired).c_str(), stdout);
  std::printf("outputs: %s/{sweep.yaml,runs.csv,summary.csv} (every metric in summary.csv)\n",
              a.out.c_str());
  for (const std::string& f : result.files)
    if (f.ends_with(".png") || f.ends_with(".svg")) std::printf("figure: %s\n", f.c_str());
  // The page a person opens: the summary, the figures, the spec and the scenario, the versions.
  const fs::path out = a.out;
  ReportSection section;
  section.title = "Summary over " + std::to_string(result.rows.size()) + " runs" +
                  (failed ? " (" + std::to_string(failed) + " failed)" : "");
  section.text = format_summary(result.summary, headline_metrics(result.summary)) +
                 format_paired(result.paired);
  for (const std::string& f : result.files)
    if (f.ends_with(".png") || f.ends_with(".svg")) section.figures.emplace_back(f);
  section.scenarios.emplace_back("sweep.yaml", read_text_file(out / "sweep.yaml"));
  try {
    const fs::path config = resolve_spec(spec).config;  // absolute, as sweep.yaml has it
    if (!config.empty())
      section.scenarios.emplace_back(config.filename().string(), read_text_file(config));
  } catch (const std::exception&) {
    // run_sweep resolved the same spec: this cannot fail after it, and the page does without.
  }
  for (const char* f : {"sweep.yaml", "runs.csv", "summary.csv", "paired.csv"})
    if (fs::exists(out / f)) section.links.emplace_back(f, out / f);
  Report report;
  report.title = "tracklab sweep: " + a.out;
  report.summary =
      "Every metric of every run is in runs.csv; summary.csv has each metric's "
      "statistics per controller.";
  report.sections.push_back(std::move(section));
  std::printf("report: %s\n", write_report(out, report).c_str());
  folder.keep();
  if (failed > 0)
    std::printf("%zu of %zu runs failed: see the status and error columns of runs.csv%s\n", failed,
                result.rows.size(),
                spec.keep == "none" ? "" : (", and their folders in " + a.out + "/runs/").c_str());
  else
    std::printf("all %zu runs complete\n", result.rows.size());
  return 0;
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Run a scenario over a grid of values and random draws, on every core or rank");
  cmd->add_option("--config", a->config, "Scenario YAML every run starts from")
      ->check(CLI::ExistingFile);
  cmd->add_option("--spec", a->spec_file, "Sweep spec YAML (a sweep.yaml repeats that sweep)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--controllers", a->controllers,
                  "Controllers compared on the same runs, comma-separated (default: the config's)");
  cmd->add_option("--grid", a->grid, "KEY=LO:HI:N or KEY=v1,v2,...: values that multiply");
  cmd->add_option("--random", a->random,
                  "KEY=uniform(a,b) | normal(mu,sigma) | lognormal(mu,sigma): drawn per sample");
  cmd->add_option("--samples", a->samples, "Random draws per grid point (default 1)")
      ->check(whole_number_in(1))
      ->each([a](const std::string&) { a->has_samples = true; });
  cmd->add_option("--seed", a->seed, "The seed of every random draw (default 1)")
      ->each([a](const std::string&) { a->has_seed = true; });
  cmd->add_option("--jobs,-j", a->jobs, "Worker threads (per MPI rank); 0: one per core")
      ->capture_default_str();
  cmd->add_option("--keep", a->keep, "Per-run folders kept in OUT/runs/: all | failed | none")
      ->check(CLI::IsMember({"all", "failed", "none"}));
  cmd->add_option("--set", a->set, "KEY=VALUE fixed for every run (repeatable)");
  cmd->add_option("--params", a->params,
                  "Gains file (tune's tuned.yaml) for the swept controller, before --set")
      ->check(CLI::ExistingFile);
  cmd->add_option("--models", a->models, "FOPDT models YAML written by `tracklab identify`")
      ->check(CLI::ExistingFile);
  cmd->add_option("--run-timeout", a->run_timeout,
                  "Wall-clock seconds a run may take; past it the run is killed and is a failed "
                  "row (0: no limit)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--resume", a->resume, "Run only what OUT/runs.csv(.partial) does not hold");
  cmd->add_flag("--no-plots", a->no_plots, "Write no figures");
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->callback([a] {
    const int rc = sweep_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });

  // The worker process of a sweep or tune (Workers): not for people, so not in --help.
  auto fd = std::make_shared<int>(-1);
  CLI::App* worker = app.add_subcommand(kWorkerCommand, "");
  worker->group("");
  worker->add_option("fd", *fd, "The socket the point comes on")->required();
  worker->callback([fd] {
    const int rc = serve_point_process(*fd);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
