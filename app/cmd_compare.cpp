// tracklab compare: the same scenario once per controller, and the ISE table.
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "app/commands.hpp"
#include "app/comparison.hpp"

namespace tracklab::app {

namespace {

struct CompareArgs {
  std::string config, controllers = "lacr,lacr-kinematic,pi", trajectory, out = "runs/compare",
                      models;
  double duration = 0;
  std::vector<std::string> set;
  bool truth = false;
  RecordingOptions recording;
};

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

int compare_command(const CompareArgs& a) {
  if (std::isnan(a.duration)) throw std::runtime_error("--duration: expected a number of seconds");
  std::vector<std::string> o;
  if (!a.trajectory.empty()) o.push_back("trajectory.name=" + a.trajectory);
  if (a.duration > 0) o.push_back(set_number("duration", a.duration));
  o.insert(o.end(), a.set.begin(), a.set.end());
  const Scenario base = load_scenario(a.config, o);
  const auto controllers = split(a.controllers);
  if (controllers.empty()) throw std::runtime_error("--controllers: expected a,b,c");
  std::optional<std::filesystem::path> models;
  if (!a.models.empty()) models = a.models;
  install_interrupt_handlers();
  const Comparison c =
      run_comparison(base.trajectory.name, base, controllers, models, a.out, a.recording);
  std::fputs(format_ise_table(c, a.truth).c_str(), stdout);
  if (!c.complete())
    std::fprintf(stderr, "tracklab: the comparison did not run to its end: the table covers the "
                         "periods that ran\n");
  std::printf("tables: %s/ise.csv, %s/ise.json\n", a.out.c_str(), a.out.c_str());
  for (const auto& f : c.files) std::printf("  %s\n", f.c_str());
  int rc = 0;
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
  cmd->add_option("--config", a->config, "Scenario YAML")->check(CLI::ExistingFile);
  cmd->add_option("--trajectory", a->trajectory, "Trajectory name (overrides the scenario's)");
  cmd->add_option("--duration", a->duration, "Seconds to run (default: one lap)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", a->out, "Output folder")->capture_default_str();
  cmd->add_option("--set", a->set, "Override a scenario key: a.b=value (repeatable)");
  cmd->add_option("--models", a->models, "FOPDT models YAML written by `tracklab identify`")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--truth", a->truth, "Tabulate against ground truth instead of odometry");
  add_recording_options(*cmd, a->recording);
  cmd->callback([a] {
    const int rc = compare_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::app
