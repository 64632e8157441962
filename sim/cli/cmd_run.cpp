// tracklab run: one scenario, one controller, on the simulated robot or a real one.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <stdexcept>

#include "sim/cli/commands.hpp"
#include "sim/cli/options.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/run_notes.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

struct RunArgs {
  ScenarioFlags scenario;
  std::string out = "runs/latest", models;
  BackendOptions backend_options;
  RecordingOptions recording;
};

// What an interrupted run whose controller never returned can still do, on the signal watcher's
// thread: stop a robot that outlives the process, then say where the rows logged so far are. A
// backend call under way (a link waiting for its report) is bounded by the link's own timeouts:
// the stop waits for it rather than leave the robot driving.
void last_words(GuardedBackend* robot, const std::string& out) {
  std::string stopped = "the simulated robot ends with the process";
  if (robot)
    stopped = !robot->stop_within(std::chrono::milliseconds(2000))
                  ? "the robot may still be moving: its link stayed busy"
              : robot->stop_error().empty()
                  ? "the robot was stopped"
                  : "the robot may still be moving: " + robot->stop_error();
  std::fprintf(stderr,
               "tracklab: run interrupted inside the controller; %s; no metrics were written; the "
               "rows logged so far are in %s/log.csv.%d-*.tmp\n",
               stopped.c_str(), out.c_str(), static_cast<int>(::getpid()));
}

// Set while the run loop runs: a controller that calls exit() then (atexit handlers run) must not
// end `run` with exit code 0 and no outputs. (_exit() runs no handler; a sweep's worker processes
// catch that one.)
std::atomic<bool> g_running{false};

extern "C" void refuse_exit_mid_run() {
  if (!g_running.load()) return;
  std::fputs(
      "tracklab: error: the process was ended by exit() during the run (from the "
      "controller?); its outputs were not written\n",
      stderr);
  std::fflush(stdout);
  ::_exit(1);
}

int run_command(const RunArgs& a) {
  static const bool registered = std::atexit(refuse_exit_mid_run) == 0;
  (void)registered;
  const Interrupts interrupts;  // before a real robot is connected and enabled
  const Scenario scenario = naming_flags(
      a.scenario, [&] { return load_scenario(a.scenario.config, scenario_overrides(a.scenario)); });
  std::optional<std::filesystem::path> models;
  if (!a.models.empty()) models = a.models;
  if ((!a.recording.video.empty() || !a.recording.snapshots.empty()) && scenario.backend != "sim")
    throw std::runtime_error("--video/--snapshot: recording needs the simulated backend");
  // Locked before a robot is connected: a folder another run holds refuses this one first.
  // Held to the end, plots included; a refused run leaves no folder it made.
  OutputFolder out(a.out);
  PreparedRun run =
      naming_flags(a.scenario, [&] { return prepare_run(scenario, models, a.backend_options); });
  // A robot that outlives the process must be stoppable from another thread (last_words).
  GuardedBackend* guarded = nullptr;
  if (run.scenario.backend == "arcos") {
    auto g = std::make_unique<GuardedBackend>(std::move(run.backend));
    guarded = g.get();
    run.backend = std::move(g);
  }
  for (const std::string& w : replay_warnings(a.scenario.config, run))
    std::fprintf(stderr, "tracklab: warning: %s\n", w.c_str());
  for (const std::string& w : run_warnings(run))
    std::fprintf(stderr, "tracklab: warning: %s\n", w.c_str());
  // Everything that can be rejected is checked before the robot moves.
  const auto recording = std::make_unique<Recording>(a.recording, std::vector<PreparedRun*>{&run});
  out.keep();
  ProgressBar bar(run.scenario.controller.name);
  // A controller that never returns must not keep Ctrl-C from ending the process: past the
  // grace, the robot is stopped from the watcher thread and the process ends.
  // Files that could not be written (a full disk) do not hide how the run went: its metrics are
  // printed, then the error, which names the temporary holding the log.
  std::optional<std::string> lost;
  const RunOutcome outcome = [&] {
    const Interrupts::Deadline deadline = interrupts.deadline([&] { last_words(guarded, a.out); });
    RunControl control = run_control(interrupts, bar);
    control.honoured = [&] { deadline.disarm(); };
    g_running = true;
    struct Done {
      ~Done() { g_running = false; }
    } done;
    try {
      return execute_runs({&run}, {a.out}, recording.get(), control).front();
    } catch (const OutputError& e) {
      lost = e.what();
      return e.outcomes.front();
    }
  }();
  if (!lost) {
    recording->finish();
    recording->plot({a.out}, {});
  }
  const Metrics& m = outcome.metrics;
  const ErrorIndices& e = m.truth ? *m.truth : m.odometry;
  std::printf(
      "%s on %s: %zu periods, ISE%s e_x %.4g m^2, e_y %.4g m^2, e_v %.4g m^2/s^2, "
      "e_w %.4g rad^2/s^2\n",
      run.scenario.controller.name.c_str(), run.scenario.trajectory.name.c_str(), m.samples,
      m.truth ? " (truth)" : " (odometry)", e.ise.e_x, e.ise.e_y, e.ise.e_v, e.ise.e_w);
  if (lost) {
    std::fflush(stdout);  // the metrics before the error that refers to them
    throw std::runtime_error(*lost + " (the run's metrics are above)");
  }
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
