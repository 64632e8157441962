// tracklab compare: the same scenario once per controller, and the ISE table.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "sim/cli/commands.hpp"
#include "sim/cli/exit_guard.hpp"
#include "sim/cli/options.hpp"
#include "sim/core/format.hpp"
#include "sim/session/comparison.hpp"
#include "sim/session/report.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

constexpr const char* kDefaultOut = "runs/compare";

struct CompareArgs {
  ScenarioFlags scenario;
  std::string controllers = "lacr,lacr-kinematic,pi", out = kDefaultOut, models;
  bool truth = false;
  RecordingOptions recording;
};

int compare_command(const CompareArgs& a) {
  std::map<std::string, ControllerParams> own_params;  // --params FILE, per controller
  const Scenario base = naming_flags(a.scenario, [&] {
    return load_scenario(a.scenario.config, scenario_overrides(a.scenario, own_params));
  });
  std::vector<std::string> controllers = split(a.controllers, ',');
  std::erase(controllers, "");
  if (controllers.empty()) throw std::runtime_error("--controllers: expected a,b,c");
  for (const auto& [name, _] : own_params)
    if (std::find(controllers.begin(), controllers.end(), name) == controllers.end())
      throw std::runtime_error("--params: a file for '" + name + "', which --controllers lacks");
  std::optional<std::filesystem::path> models;
  if (!a.models.empty()) models = a.models;
  const Interrupts interrupts;
  OutputFolder out(a.out, kDefaultOut);  // through the report page, written last
  ProgressBar bar(a.controllers);
  // Ctrl-C must end the comparison even inside a controller that never returns.
  const Comparison c = [&] {
    const Interrupts::Deadline deadline = interrupts.deadline([] {
      std::fputs("tracklab: compare interrupted inside a controller: no tables were written\n",
                 stderr);
    });
    return run_comparison(base.trajectory.name, base, controllers, models, a.out, a.recording,
                          run_control(interrupts, bar, deadline), {}, own_params);
  }();
  for (const std::string& w : c.warnings)
    std::fprintf(stderr, "tracklab: warning: %s\n", w.c_str());
  std::fputs(format_ise_table(c, a.truth).c_str(), stdout);
  if (!c.complete())
    std::fprintf(stderr,
                 "tracklab: the comparison did not run to its end: the table covers the "
                 "periods that ran\n");
  std::printf("tables: %s/ise.csv, %s/ise.json\n", a.out.c_str(), a.out.c_str());
  // The page a person opens: the table, the figures, the race, the scenarios, the versions.
  const Report report = comparison_report(c, a.controllers, base.trajectory.name, a.out);
  std::printf("report: %s\n", write_report(a.out, report).c_str());
  out.keep();
  for (const auto& f : c.files) std::printf("  %s\n", f.c_str());
  int rc = 0;
  for (const std::string& e : c.figure_errors) {
    std::fprintf(stderr, "tracklab: error: %s\n", e.c_str());
    rc = 1;
  }
  for (const auto& col : c.columns) {
    if (col.outcome.status == RunStatus::failed) {
      std::fprintf(stderr, "tracklab: %s failed: %s\n", col.controller.c_str(),
                   col.outcome.error.c_str());
      rc = 1;
    } else if (col.outcome.status == RunStatus::interrupted && rc == 0) {
      rc = 130;
    }
  }
  return rc;
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* cmd =
      app.add_subcommand("compare", "Run one scenario per controller and tabulate the ISE");
  cmd->add_option("--controllers", a->controllers, "Comma-separated plugin names or paths")
      ->capture_default_str();
  add_scenario_flags(*cmd, a->scenario, false);
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--models", a->models, "FOPDT models YAML written by `tracklab identify`")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--truth", a->truth, "Tabulate against ground truth instead of odometry");
  add_recording_options(*cmd, a->recording);
  cmd->callback([a] {
    run_guarded();  // a controller's _exit() must not end compare with 0 and no tables
    const int rc = compare_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
