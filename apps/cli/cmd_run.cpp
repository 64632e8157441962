// tracklab run: one scenario, one controller, on the simulated robot or a real one.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>

#include "apps/cli/commands.hpp"
#include "apps/cli/options.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

struct RunArgs {
  ScenarioFlags scenario;
  std::string out = "runs/latest", models;
  BackendOptions backend_options;
  RecordingOptions recording;
};

int run_command(const RunArgs& a) {
  const Interrupts interrupts;  // before a real robot is connected and enabled
  const Scenario scenario = load_scenario(a.scenario.config, scenario_overrides(a.scenario));
  std::optional<std::filesystem::path> models;
  if (!a.models.empty()) models = a.models;
  if ((!a.recording.video.empty() || !a.recording.snapshots.empty()) && scenario.backend != "sim")
    throw std::runtime_error("--video/--snapshot: recording needs the simulated backend");
  PreparedRun run = prepare_run(scenario, models, a.backend_options);
  // Everything that can be rejected is checked before the robot moves.
  const bool created = !std::filesystem::exists(a.out);
  prepare_output_dir(a.out);  // first: a video or snapshot may be asked for inside it
  std::unique_ptr<Recording> recording;
  try {
    recording = std::make_unique<Recording>(a.recording, std::vector<PreparedRun*>{&run});
  } catch (...) {
    std::error_code ec;
    if (created) std::filesystem::remove(a.out, ec);  // refused: leave no empty folder behind
    throw;
  }
  ProgressBar bar(run.scenario.controller.name);
  const RunOutcome outcome =
      execute_runs({&run}, {a.out}, recording.get(), run_control(interrupts, bar)).front();
  recording->finish();
  recording->plot({a.out}, {});
  const Metrics& m = outcome.metrics;
  const ErrorIndices& e = m.truth ? *m.truth : m.odometry;
  std::printf(
      "%s on %s: %zu periods, ISE%s e_x %.4g m^2, e_y %.4g m^2, e_v %.4g m^2/s^2, "
      "e_w %.4g rad^2/s^2\n",
      run.scenario.controller.name.c_str(), run.scenario.trajectory.name.c_str(), m.samples,
      m.truth ? " (truth)" : " (odometry)", e.ise.e_x, e.ise.e_y, e.ise.e_v, e.ise.e_w);
  std::printf("outputs: %s/{log.csv,metrics.json,run.yaml}\n", a.out.c_str());
  for (const auto& f : recording->files()) std::printf("recorded: %s\n", f.c_str());
  if (outcome.status == RunStatus::interrupted) {
    std::fprintf(stderr, "tracklab: run interrupted at t = %.1f s; the robot was stopped\n",
                 outcome.last_t);
    return 130;
  }
  if (outcome.status == RunStatus::failed)
    throw std::runtime_error(outcome.error +
                             " (the robot was stopped; the log up to this point "
                             "is in " +
                             a.out + ")");
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Run one controller on a scenario and log it");
  add_scenario_flags(*cmd, a->scenario, true);
  cmd->add_option("--out", a->out, "Output folder for log.csv, metrics.json, run.yaml")
      ->capture_default_str();
  cmd->add_option("--models", a->models, "FOPDT models YAML written by `tracklab identify`")
      ->check(CLI::ExistingFile);
  cmd->add_option("--backend", a->scenario.backend, "sim | arcos");
  cmd->add_option("--serial", a->backend_options.serial, "arcos: serial device, e.g. /dev/ttyUSB0");
  cmd->add_option("--connect", a->backend_options.connect,
                  "arcos: HOST:PORT (default localhost:8101)");
  cmd->add_flag("--dry-run", a->backend_options.dry_run,
                "arcos: print the packets that would be sent, send nothing");
  add_recording_options(*cmd, a->recording);
  cmd->callback([a] {
    const int rc = run_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
