// tracklab run: one scenario, one controller, on the simulated robot or a real one.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>

#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/session/run_notes.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

constexpr const char* kDefaultOut = "runs/latest";

struct RunArgs {
  ScenarioFlags scenario;
  std::string out = kDefaultOut, models;
  BackendOptions backend_options;
  RecordingOptions recording;
};

int run_command(const RunArgs& a) {
  const Interrupts interrupts;  // before a real robot is connected and enabled
  const Scenario scenario = naming_flags(
      a.scenario, [&] { return load_scenario(a.scenario.config, scenario_overrides(a.scenario)); });
  std::optional<std::filesystem::path> models;
  if (!a.models.empty()) models = a.models;
  if ((!a.recording.video.empty() || !a.recording.snapshots.empty()) && scenario.backend != "sim")
    throw std::runtime_error("--video/--snapshot: recording needs the simulated backend");
  // Locked before a robot is connected: a folder another run holds refuses this one first.
  // Held to the end, plots included; a refused run leaves no folder it made.
  OutputFolder out(a.out, kDefaultOut);
  PreparedRun run =
      naming_flags(a.scenario, [&] { return prepare_run(scenario, models, a.backend_options); });
  for (const std::string& w : replay_warnings(a.scenario.config, run))
    std::fprintf(stderr, "tracklab: warning: %s\n", w.c_str());
  for (const std::string& w : run_warnings(run))
    std::fprintf(stderr, "tracklab: warning: %s\n", w.c_str());
  // Everything that can be rejected is checked before the robot moves.
  const auto recording = std::make_unique<Recording>(a.recording, std::vector<PreparedRun*>{&run});
  out.keep();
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
  // Only a stop that reached the robot is reported as one.
  const std::string stopped = outcome.stop_error.empty()
                                  ? std::string("the robot was stopped")
                                  : "the robot may still be moving: " + outcome.stop_error;
  if (outcome.status == RunStatus::interrupted) {
    std::fprintf(stderr, "tracklab: run interrupted at t = %.1f s; %s\n", outcome.last_t,
                 stopped.c_str());
    return 130;
  }
  if (outcome.status == RunStatus::failed)
    throw std::runtime_error(outcome.error + " (" + stopped + "; the log up to this point is in " +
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
  cmd->add_option("--backend", a->scenario.backend, "sim | model | arcos");
  cmd->add_option("--serial", a->backend_options.serial, "arcos: serial device, e.g. /dev/ttyUSB0");
  cmd->add_option("--connect", a->backend_options.connect,
                  "arcos: HOST:PORT (default localhost:8101)");
  cmd->add_flag("--dry-run", a->backend_options.dry_run,
                "arcos: print the packets that would be sent, send nothing");
  cmd->add_flag("--lockstep", a->backend_options.lockstep,
                "arcos: against `tracklab serve --lockstep`, the world waits for each command "
                "(deterministic; other ARCOS robots ignore it)");
  add_recording_options(*cmd, a->recording);
  cmd->callback([a] {
    const int rc = run_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
