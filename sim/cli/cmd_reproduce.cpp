// tracklab reproduce paper: the paper's Table 1 (lacr vs lacr-kinematic, square) on two plants,
// the FOPDT model (the paper's own simulation) and the Bullet robot, and Table 2 (pi vs lacr,
// square and circle) on the Bullet robot, our numbers beside the paper's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "sim/batch/tune.hpp"
#include "sim/cli/commands.hpp"
#include "sim/cli/exit_guard.hpp"
#include "sim/cli/options.hpp"
#include "sim/core/atomic_file.hpp"
#include "sim/core/data_path.hpp"
#include "sim/core/format.hpp"
#include "sim/session/comparison.hpp"
#include "sim/session/params_file.hpp"
#include "sim/session/report.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

namespace fs = std::filesystem;

struct ReproduceArgs {
  std::string what = "paper", out = "runs/paper", models;
  std::vector<std::string> set, params;
  bool videos = false, tuned = false;
  std::size_t budget = 30;
  RecordingOptions recording;
};

// --tuned: what every controller is tuned for, the same for all of them. The four ISE the
// paper's tables report, against odometry as it measured them, with equal weights: a gain set
// that buys one error with another gets no credit for it.
constexpr const char* kTunedObjective =
    "ise.odometry.e_x + ise.odometry.e_y + ise.odometry.e_v + ise.odometry.e_w";

// The parameters each controller has to tune: the kinematic layer's gains for all, and LACr's
// inner-loop gains. PI's inner gains default to the Ziegler-Nichols rule (a 0 sentinel within
// [0, 1000]), which a box search cannot start from; they stay with the rule.
const std::vector<std::pair<std::string, std::vector<std::string>>> kTunedParams = {
    {"lacr", {"k_x", "k_y", "k_theta", "k1", "k2", "k3", "k4"}},
    {"lacr-kinematic", {"k_x", "k_y", "k_theta"}},
    {"pi", {"k_x", "k_y", "k_theta"}},
};

struct Tables {
  std::vector<Comparison> results;
  std::string report, checks;
  std::vector<bool> holds;                                  // each check, in order
  std::vector<std::string> names;                           // what each check asks
  std::vector<const std::vector<ErrorComponents>*> papers;  // the paper's columns per result
  bool complete = false;
};

// Guevara et al. (2019), Tables 1 and 2, as printed.
const std::vector<ErrorComponents> kTable1Square = {{0.1157, 0.09316, 0.0993, 0.2551},
                                                    {0.1297, 0.0933, 0.1021, 0.2523}};
const std::vector<ErrorComponents> kTable2Square = {{1.1445, 0.0926, 1.3743, 0.4573},
                                                    {1.4014, 0.081, 1.3701, 0.1164}};
const std::vector<ErrorComponents> kTable2Circle = {{0.5829, 1.8225, 2.2751, 5.5697},
                                                    {0.5336, 1.7816, 2.2417, 5.1885}};

fs::path world(const char* name) {
  return data_root() / "worlds" / name;
}

// The kinematic layer's settings every controller of a table shares (the built-ins' common
// defaults, stated here so the tables say what they ran): a table compares the speed loops.
// --set changes them for every controller, --params FILE for one on purpose.
const std::vector<std::pair<std::string, std::string>> kTableKinematic = {
    {"k_x", "0.9"}, {"k_y", "0.9"}, {"k_theta", "0.9"}, {"theta_ez_estimate", "16"}};

std::string kinematic_settings() {
  std::string text;
  for (const auto& [k, v] : kTableKinematic) text += (text.empty() ? "" : ", ") + k + " = " + v;
  return "Kinematic layer, every controller of every table: " + text +
         " (--set for all, --params FILE for one)\n";
}

// The paper's three tables with per-controller parameters `own` into out/<table>/.
Tables run_tables(const ReproduceArgs& a, const fs::path& out,
                  const std::map<std::string, ControllerParams>& own,
                  const std::optional<fs::path>& models, const Interrupts& interrupts,
                  const std::string& label) {
  struct Experiment {
    const char* title;
    const char* scenario;
    std::vector<std::string> controllers;
    const std::vector<ErrorComponents>* paper;
    const char* dir;
    const char* backend;  // the plant: "model" (the paper's simulation) or "sim" (Bullet)
  };
  const Experiment experiments[] = {
      {"Table 1: square, LACr vs conventional LACr, FOPDT model plant",
       "paper-square.yaml",
       {"lacr", "lacr-kinematic"},
       &kTable1Square,
       "table1-square-model",
       "model"},
      {"Table 1: square, LACr vs conventional LACr, Bullet robot",
       "paper-square.yaml",
       {"lacr", "lacr-kinematic"},
       &kTable1Square,
       "table1-square",
       "sim"},
      {"Table 2: square, PI vs LACr, Bullet robot",
       "paper-square.yaml",
       {"pi", "lacr"},
       &kTable2Square,
       "table2-square",
       "sim"},
      {"Table 2: circle, PI vs LACr, Bullet robot",
       "paper-circle.yaml",
       {"pi", "lacr"},
       &kTable2Circle,
       "table2-circle",
       "sim"},
  };
  Tables t;
  const std::string settings = kinematic_settings();
  std::fputs(settings.c_str(), stdout);
  t.report += settings;
  for (const Experiment& e : experiments) {
    std::vector<std::string> set = {std::string("backend=") + e.backend};
    for (const auto& [k, v] : kTableKinematic) set.push_back("controller." + k + "=" + v);
    set.insert(set.end(), a.set.begin(), a.set.end());
    const Scenario s = load_scenario(world(e.scenario), set);
    RecordingOptions rec = a.recording;
    // The model plant has no body to draw; its table is plotted, not filmed.
    if (a.videos && s.backend == "sim") rec.video = (out / e.dir / "race.mp4").string();
    ProgressBar bar(e.dir);
    {
      // Ctrl-C must end the table even inside a controller that never returns.
      const Interrupts::Deadline deadline = interrupts.deadline([] {
        std::fputs(
            "tracklab: reproduce interrupted inside a controller: the report was not "
            "written\n",
            stderr);
      });
      t.results.push_back(run_comparison(label + e.title, s, e.controllers, models, out / e.dir,
                                         rec, run_control(interrupts, bar, deadline), {}, own));
    }
    t.papers.push_back(e.paper);
    const std::string table = format_ise_table(t.results.back(), false, e.paper);
    std::fputs(table.c_str(), stdout);
    std::fputs("\n", stdout);
    t.report += table + "\n";
    if (interrupts.requested()) break;
  }

  // The shapes the paper's conclusions rest on, checked on our numbers.
  auto check = [&](bool ok, const std::string& what) {
    t.checks += std::string(ok ? "  [ok]   " : "  [DIFF] ") + what + "\n";
    t.holds.push_back(ok);
    t.names.push_back(what.substr(0, what.find(" (")));
  };
  t.complete =
      t.results.size() == 4 && std::all_of(t.results.begin(), t.results.end(),
                                           [](const Comparison& c) { return c.complete(); });
  if (t.complete) {
    // The paper's Table 1 conclusion ("the results are very close") on each plant.
    for (int i : {0, 1}) {
      const auto& t1 = t.results[i].columns;
      const ErrorComponents &l = ise_of(t1[0].outcome.metrics, false),
                            &k = ise_of(t1[1].outcome.metrics, false);
      for (auto [name, f] : {std::pair{"e_x", &ErrorComponents::e_x},
                             {"e_y", &ErrorComponents::e_y},
                             {"e_v", &ErrorComponents::e_v},
                             {"e_w", &ErrorComponents::e_w}}) {
        const double rel = std::abs(l.*f - k.*f) / std::max(std::abs(k.*f), 1e-12);
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "Table 1 %s, %s: lacr and lacr-kinematic within 25 %% (%.1f %%)", name,
                      i == 0 ? "model plant" : "Bullet robot", 100 * rel);
        check(rel <= 0.25, buf);
      }
    }
    for (int i : {2, 3}) {
      const auto& cols = t.results[i].columns;
      const double pi_w = ise_of(cols[0].outcome.metrics, false).e_w;
      const double lacr_w = ise_of(cols[1].outcome.metrics, false).e_w;
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "Table 2 %s, Bullet robot: lacr's e_w ISE below pi's (%.4g vs %.4g)",
                    i == 2 ? "square" : "circle", lacr_w, pi_w);
      check(lacr_w < pi_w, buf);
    }
    std::printf("What the paper's conclusions rest on%s:\n%s", label.empty() ? "" : " (tuned)",
                t.checks.c_str());
  }
  t.report += "checks:\n" + t.checks;
  return t;
}

// --tuned: each controller tuned on the paper's square for kTunedObjective; its best gains.
std::map<std::string, ControllerParams> tune_all(const ReproduceArgs& a, const fs::path& out,
                                                 const std::map<std::string, ControllerParams>& own,
                                                 const std::optional<fs::path>& models,
                                                 const Interrupts& interrupts,
                                                 std::string& report) {
  std::map<std::string, ControllerParams> tuned = own;
  const std::unique_ptr<PointRunner> runner = make_thread_runner(0);
  std::printf("Tuning each controller on the paper's square, %zu evaluations each, for\n  %s\n\n",
              a.budget, kTunedObjective);
  report += std::string("tuned for: ") + kTunedObjective + " on paper-square.yaml\n";
  for (const auto& [controller, params] : kTunedParams) {
    TuneSpec spec;
    spec.scenarios = {world("paper-square.yaml")};
    if (const auto it = own.find(controller); it != own.end())
      for (const auto& [k, v] : it->second) spec.set.push_back("controller." + k + "=" + v);
    spec.set.insert(spec.set.end(), a.set.begin(), a.set.end());
    spec.controller = controller;
    spec.params = params;
    spec.objective = kTunedObjective;
    spec.budget = a.budget;
    TuneOptions options;
    options.out_dir = out / "tuned" / controller;
    options.models = models;
    options.stop = interrupts.token();
    ProgressBar bar("tune " + controller, true, "evaluations");  // a line per 10 % in a log
    options.progress = [&](const Evaluation& e, const Evaluation&) {
      bar.update(static_cast<double>(e.index + 1), static_cast<double>(spec.budget));
    };
    const TuneResult r = tune(spec, options, *runner);
    const std::string table = controller + " (" + r.algorithm + ", " +
                              std::to_string(r.history.size()) + " evaluations):\n" +
                              format_tune_comparison(r);
    std::printf("%s\n", table.c_str());
    std::fflush(stdout);
    report += table + "\n";
    const Evaluation& best = r.history.at(r.best);
    for (std::size_t i = 0; i < r.params.size(); ++i)
      tuned[controller][r.params[i].name] = format_number(best.values[i]);
    if (interrupts.requested()) break;
  }
  return tuned;
}

// index.html: every table beside the paper's with its figures and race, the checks, the
// scenarios and the versions.
Report report_page(const fs::path& out, const Tables& base, const Tables& tuned) {
  Report page;
  page.title = "tracklab reproduce paper: Guevara et al. (2019), Tables 1 and 2";
  page.summary =
      "ISE (paper eq. 43) against odometry, as the paper measured, beside the paper's "
      "printed values. The full text is in report.txt.";
  for (const Tables* t : {&base, &tuned})
    for (std::size_t i = 0; i < t->results.size(); ++i)
      page.sections.push_back(comparison_section(
          t->results[i],
          t->results[i].columns.empty() ? out : t->results[i].columns[0].dir.parent_path(),
          i < t->papers.size() ? t->papers[i] : nullptr));
  ReportSection checks;
  checks.title = "What the paper's conclusions rest on";
  checks.text = base.checks.empty() ? "(the tables did not all run to their end)\n" : base.checks;
  if (!tuned.checks.empty())
    checks.text += "\nwith each controller's tuned gains:\n" + tuned.checks;
  checks.links.emplace_back("report.txt", out / "report.txt");
  page.sections.insert(page.sections.begin(), std::move(checks));
  return page;
}

int reproduce_command(const ReproduceArgs& a) {
  if (a.what != "paper")
    throw std::runtime_error("reproduce: unknown experiment '" + a.what + "' (expected: paper)");
  if (a.tuned && a.budget == 0) throw std::runtime_error("--budget 0: expected at least 1");
  std::optional<fs::path> models;
  if (!a.models.empty()) models = a.models;
  const fs::path out = a.out;
  const Interrupts interrupts;
  // The tables' folders inside are locked by each comparison; this one holds report.txt.
  const FolderLock lock = prepare_output_dir(out);
  // --params FILE: each file's values on its own controller, in every table.
  std::map<std::string, ControllerParams> own;
  for (const std::string& file : a.params) {
    const ParamsFile p = load_params_file(file);
    if (p.controller != "lacr" && p.controller != "lacr-kinematic" && p.controller != "pi")
      throw std::runtime_error("--params " + file + ": gains for '" + p.controller +
                               "', which the paper's tables do not run (lacr, lacr-kinematic, pi)");
    if (own.count(p.controller))
      throw std::runtime_error("--params " + file + ": a second file for '" + p.controller + "'");
    for (const auto& [k, v] : p.values) own[p.controller][k] = v;
  }

  std::string report;
  std::map<std::string, ControllerParams> tuned;
  if (a.tuned) tuned = tune_all(a, out, own, models, interrupts, report);
  Tables base;
  if (!interrupts.requested()) {
    base = run_tables(a, out, own, models, interrupts, "");
    report += base.report;
  }
  Tables best;
  if (a.tuned && !interrupts.requested()) {
    best = run_tables(a, out / "tuned", tuned, models, interrupts, "Tuned gains: ");
    report += "\nwith each controller's tuned gains:\n" + best.report;
    if (base.complete && best.complete) {
      std::string verdict = "\nDo the paper's conclusions hold at every controller's best gains?\n";
      for (std::size_t i = 0; i < base.holds.size() && i < best.holds.size(); ++i)
        verdict += std::string("  ") + (best.holds[i] ? "[holds]   " : "[fails]   ") +
                   best.names[i] + " (default gains: " + (base.holds[i] ? "holds" : "fails") +
                   ")\n";
      std::size_t kept = 0;
      for (bool h : best.holds) kept += h;
      verdict += "  " + std::to_string(kept) + " of " + std::to_string(best.holds.size()) +
                 " checks hold with tuned gains (default gains: " +
                 std::to_string(std::count(base.holds.begin(), base.holds.end(), true)) + ")\n";
      // The last two checks are Table 2's e_w on the square and on the circle.
      const std::size_t n = best.holds.size();
      const bool square = n == 10 && best.holds[n - 2], circle = n == 10 && best.holds[n - 1];
      verdict += std::string("  LACr's e_w below PI's: ") +
                 (square && circle ? "still holds on both trajectories"
                  : square         ? "holds on the square only"
                  : circle         ? "holds on the circle only"
                                   : "no longer holds") +
                 "\n";
      std::fputs(verdict.c_str(), stdout);
      report += verdict;
    }
  }
  write_file_atomically(out / "report.txt", report);
  std::printf("report: %s\n", (out / "report.txt").c_str());
  std::printf("page: %s\n", write_report(out, report_page(out, base, best)).c_str());
  for (const Tables* t : {&base, &best})
    for (const auto& r : t->results)
      for (const auto& f : r.files)
        // The tables' own figures and videos; each run's folder has its figures too.
        if (fs::path(f).parent_path().parent_path() == out ||
            fs::path(f).parent_path().parent_path() == out / "tuned")
          std::printf("  %s\n", f.c_str());
  for (const Tables* t : {&base, &best})
    for (const auto& r : t->results)
      for (const auto& c : r.columns)
        if (c.outcome.status == RunStatus::failed) {
          std::fprintf(stderr, "tracklab: %s failed: %s\n", c.controller.c_str(),
                       c.outcome.error.c_str());
          return 1;
        }
  for (const Tables* t : {&base, &best})
    for (const auto& r : t->results)
      if (!r.figure_errors.empty()) {
        std::fprintf(stderr, "tracklab: error: %s\n", r.figure_errors.front().c_str());
        return 1;
      }
  return interrupts.requested() ? 130 : 0;
}

}  // namespace

void add_reproduce_command(CLI::App& app) {
  auto a = std::make_shared<ReproduceArgs>();
  CLI::App* cmd = app.add_subcommand("reproduce", "Run a published experiment: `reproduce paper`");
  cmd->add_option("experiment", a->what, "paper: Guevara et al. 2019, Tables 1 and 2")->required();
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--set", a->set, "Override a scenario key in every run: a.b=value");
  cmd->add_option("--params", a->params,
                  "A controller's parameters from a file (tune's tuned.yaml), on that controller "
                  "in every table; repeatable")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--tuned", a->tuned,
                "Tune each controller on the paper's square first, then run the tables with "
                "those gains beside the default-gain ones");
  cmd->add_option("--budget", a->budget, "--tuned: evaluations per controller")
      ->check(whole_number_in(1))
      ->capture_default_str();
  cmd->add_option("--models", a->models, "FOPDT models YAML written by `tracklab identify`")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--videos", a->videos,
                "Record each table's race, all its controllers in one video: DIR/race.mp4");
  add_recording_options(*cmd, a->recording);
  cmd->callback([a] {
    if (!a->recording.video.empty())
      throw std::runtime_error("reproduce: use --videos (one video per table), not --video");
    run_guarded();  // a controller's _exit() must not end reproduce with 0 and no tables
    const int rc = reproduce_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
