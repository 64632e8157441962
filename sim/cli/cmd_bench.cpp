// tracklab bench: a suite of tracking tasks for several controllers on the same robots and seeds,
// a leaderboard with paired statistics, and the verdict in one sentence.
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/batch/bench.hpp"
#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/cli/workers.hpp"
#include "sim/core/data_path.hpp"
#include "sim/core/format.hpp"
#include "sim/session/params_file.hpp"
#include "sim/session/report.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

namespace fs = std::filesystem;

struct BenchArgs {
  std::string suite, controllers, baseline, out;
  std::vector<std::string> params;
  std::uint64_t seed = 1;
  unsigned jobs = 0;
  double run_timeout = 0;
  bool resume = false, no_plots = false;
};

BenchSpec spec_from(const BenchArgs& a) {
  BenchSpec spec;
  const fs::path suite =
      a.suite.empty() ? data_root() / "worlds" / "bench" / "standard.yaml" : fs::path(a.suite);
  spec.suite = load_bench_suite(suite);
  for (const std::string& c : split(a.controllers, ','))
    if (!c.empty()) spec.entries.push_back(parse_bench_entry(c));
  // --params NAME=FILE: that entry's gains.
  for (const std::string& p : a.params) {
    const auto eq = p.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == p.size())
      throw std::invalid_argument("--params " + p +
                                  ": expected NAME=FILE, NAME one of --controllers (lacr@tuned)");
    const std::string name = p.substr(0, eq), file = p.substr(eq + 1);
    BenchEntry* entry = nullptr;
    for (BenchEntry& e : spec.entries)
      if (e.name == name) entry = &e;
    if (!entry)
      throw std::invalid_argument("--params " + p + ": " + name + " is not one of --controllers");
    const ParamsFile params = load_params_file(file);
    check_params_controller(params, entry->controller);
    const auto o = params_overrides(params);
    entry->set.insert(entry->set.end(), o.begin(), o.end());
  }
  spec.baseline = a.baseline;
  spec.seed = a.seed;
  return spec;
}

std::string fixed(double v, const char* format = "%.3g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// index.html: the verdict first, the leaderboard, then one table per task with the best mean of
// each metric marked, the figures, bench.yaml.
Report bench_report(const BenchSpec& spec, const BenchResult& r, const fs::path& out) {
  Report report;
  report.title = "tracklab bench: " + spec.suite.name + " v" + std::to_string(spec.suite.version);
  report.summary = r.verdict;
  const std::string base = spec.baseline.empty() ? spec.entries.front().name : spec.baseline;
  ReportSection board;
  board.title = "Leaderboard";
  ReportTable t;
  t.caption = "Score: geometric mean ratio of the RMS position error to " + base +
              "'s on the same robots and seeds (below 1 is better; a failed run counts as " +
              format_number(kFailureRatio) + " x). Equal ranks: not significantly different.";
  t.header = {"rank",         "controller",  "score", "95 % CI",
              "tasks better", "tasks worse", "runs",  "failed"};
  for (const LeaderboardRow& row : r.leaderboard)
    t.rows.push_back(
        {std::to_string(row.rank), row.entry, fixed(row.score, "%.3f"),
         "[" + fixed(row.score_ci.lo, "%.3f") + ", " + fixed(row.score_ci.hi, "%.3f") + "]",
         std::to_string(row.better), std::to_string(row.worse), std::to_string(row.runs),
         std::to_string(row.failures)});
  board.tables.push_back(std::move(t));
  for (const std::string& f : r.files)
    if (f.ends_with(".png")) board.figures.emplace_back(f);
  for (const char* f :
       {"leaderboard.md", "leaderboard.csv", "paired.csv", "runs.csv", "bench.yaml"})
    board.links.emplace_back(f, out / f);
  report.sections.push_back(std::move(board));

  ReportSection tasks;
  tasks.title = "Tasks";
  for (std::size_t i = 0; i < spec.suite.tasks.size(); ++i) {
    const BenchTask& task = spec.suite.tasks[i];
    ReportTable tt;
    tt.caption = std::to_string(i + 1) + ". " + task.name +
                 ": mean over complete runs (* the best); vs " + base +
                 ": paired mean difference of the RMS position error with its 95 % bootstrap "
                 "CI, Holm-adjusted Wilcoxon p";
    tt.header = {"controller", "failed"};
    for (const BenchMetric& m : bench_metrics())
      tt.header.push_back(std::string(m.name) + " (" + m.unit + ")");
    tt.header.push_back("difference vs " + base + " (m)");
    tt.header.push_back("p (Holm)");
    std::map<std::string, std::map<std::string, double>> means;
    std::map<std::string, std::size_t> failed;
    for (const BenchEntry& e : spec.entries) {
      std::map<std::string, std::size_t> counts;
      for (const BenchRun& run : r.runs) {
        if (run.task != task.name || run.entry != e.name) continue;
        if (run.status != "complete") {
          ++failed[e.name];
          continue;
        }
        for (const auto& [k, v] : run.metrics) {
          means[e.name][k] += v;
          ++counts[k];
        }
      }
      for (auto& [k, v] : means[e.name]) v /= static_cast<double>(counts[k]);
    }
    std::map<std::string, double> best;
    for (const BenchMetric& m : bench_metrics())
      for (const auto& [entry, values] : means)
        if (values.count(m.name) && (!best.count(m.name) || values.at(m.name) < best[m.name]))
          best[m.name] = values.at(m.name);
    for (const BenchEntry& e : spec.entries) {
      std::vector<std::string> row{e.name, std::to_string(failed[e.name])};
      for (const BenchMetric& m : bench_metrics()) {
        const auto it = means[e.name].find(m.name);
        if (it == means[e.name].end()) {
          row.push_back("-");
          continue;
        }
        row.push_back(fixed(it->second) + (it->second == best[m.name] ? " *" : ""));
      }
      std::string diff = "-", p = "-";
      for (const PairedComparison& c : r.comparisons)
        if (c.task == task.name && c.entry == e.name && c.against == base) {
          diff = fixed(c.mean_difference) + " [" + fixed(c.difference_ci.lo) + ", " +
                 fixed(c.difference_ci.hi) + "]";
          p = fixed(c.p_holm) + (c.verdict < 0 ? " better" : c.verdict > 0 ? " worse" : "");
        }
      row.push_back(diff);
      row.push_back(p);
      tt.rows.push_back(std::move(row));
    }
    tasks.tables.push_back(std::move(tt));
  }
  tasks.scenarios.emplace_back("bench.yaml", read_text_file(out / "bench.yaml"));
  report.sections.push_back(std::move(tasks));
  return report;
}

int bench_command(const BenchArgs& a) {
  const Interrupts interrupts;
  Workers workers("bench", a.jobs, interrupts.token());
  if (!workers.runner()) return 0;
  const BenchSpec spec = spec_from(a);
  BenchOptions options;
  options.out_dir = a.out;
  options.resume = a.resume;
  options.plots = !a.no_plots;
  options.stop = interrupts.token();
  options.run_timeout = a.run_timeout;
  ProgressBar bar("bench", true, "runs");
  options.progress = [&](const SweepProgress& p) {
    bar.update(double(p.done), double(p.total), std::to_string(p.failed) + " failed");
  };
  OutputFolder folder(a.out);
  const auto start = std::chrono::steady_clock::now();
  const BenchResult result = run_bench(spec, options, *workers.runner());
  workers.finish();
  if (!result.complete) {
    std::fprintf(stderr,
                 "tracklab: bench interrupted; the runs done are kept in %s/runs/.\n  the same "
                 "command with --resume runs the rest\n",
                 a.out.c_str());
    folder.keep();
    return 130;
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fputs(leaderboard_markdown(spec, result).c_str(), stdout);
  std::printf("statistics: %.3g s of %.3g s (%.2g %%)\n", result.stats_seconds, wall,
              100 * result.stats_seconds / wall);
  std::printf("outputs: %s/{leaderboard.md,leaderboard.csv,paired.csv,runs.csv,bench.yaml}\n",
              a.out.c_str());
  std::printf("report: %s\n", write_report(a.out, bench_report(spec, result, a.out)).c_str());
  folder.keep();
  return 0;
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Benchmark controllers on a suite of tasks: leaderboard, paired statistics");
  cmd->add_option("--suite", a->suite, "Suite YAML (default: worlds/bench/standard.yaml)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--controllers", a->controllers,
                  "Controllers compared, comma-separated; NAME@VARIANT names one twice "
                  "(lacr@default,lacr@tuned)")
      ->required();
  cmd->add_option("--params", a->params, "NAME=FILE: gains file (tune's tuned.yaml) for NAME");
  cmd->add_option("--baseline", a->baseline,
                  "The controller scores are relative to (default: the first)");
  cmd->add_option("--seed", a->seed, "The seed of every random draw (default 1)");
  cmd->add_option("--jobs,-j", a->jobs, "Worker threads; 0: one per core")->capture_default_str();
  cmd->add_option("--run-timeout", a->run_timeout,
                  "Wall-clock seconds a run may take; past it the run is killed and failed")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--resume", a->resume, "Run only what OUT does not hold yet");
  cmd->add_flag("--no-plots", a->no_plots, "Write no figures");
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->callback([a] {
    const int rc = bench_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
