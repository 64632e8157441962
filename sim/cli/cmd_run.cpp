// tracklab run: one scenario, one controller, on the simulated robot or a real one.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include "sim/cli/commands.hpp"
#include "sim/cli/exit_guard.hpp"
#include "sim/cli/options.hpp"
#include "sim/hardware/arcos/server.hpp"
#include "sim/serve/served_world.hpp"
#include "sim/session/backends.hpp"
#include "sim/session/run_notes.hpp"

namespace tracklab::cli {

using namespace tracklab::session;

namespace {

constexpr const char* kDefaultOut = "runs/latest";

// The exit codes of `run` (docs/real-robot.md lists them for the user).
constexpr int kExitFenced = 3;         // left the fence: braked to rest and stopped
constexpr int kExitOverrun = 4;        // the controller missed its deadline: stopped
constexpr int kExitDeclined = 5;       // the rehearsal's question answered no
constexpr int kExitInterrupted = 130;  // Ctrl-C, SIGTERM, SIGHUP or the stop key

constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

struct RunArgs {
  ScenarioFlags scenario;
  std::string out = kDefaultOut, models;
  BackendOptions backend_options;
  RecordingOptions recording;
  // --max-v and the others become limits.* overrides; unset: NaN.
  double max_v = kUnset, max_w = kUnset, max_accel = kUnset, max_alpha = kUnset;
  double soft_start = kUnset, deadline = kUnset;
  std::string fence;
  bool rehearse = false, yes = false;
};

// The caps' flags as scenario overrides (so run.yaml records them), after --set's.
ScenarioFlags with_limit_flags(const RunArgs& a) {
  ScenarioFlags f = a.scenario;
  const std::pair<const char*, double> flags[] = {{"limits.max_v", a.max_v},
                                                  {"limits.max_w", a.max_w},
                                                  {"limits.max_accel", a.max_accel},
                                                  {"limits.max_alpha", a.max_alpha}};
  for (const auto& [key, value] : flags)
    if (!std::isnan(value)) f.set.push_back(set_number(key, value));
  return f;
}

// The run's stops from the flags; what is left unset takes the backend's default.
SafetyOptions safety_flags(const RunArgs& a) {
  SafetyOptions o;
  if (!std::isnan(a.soft_start)) o.soft_start = a.soft_start;
  if (!std::isnan(a.deadline)) o.deadline = a.deadline;
  o.deadline_misses = a.backend_options.safety.deadline_misses;
  if (a.fence == "none")
    o.no_fence = true;
  else if (!a.fence.empty())
    o.fence = parse_fence(a.fence, "--fence");
  return o;
}

// The rehearsal: the same command line against the simulated Pioneer, served in this process
// in lockstep and driven through the ARCOS wire by the arcos backend, with the caps, soft start,
// fence and deadline the real run will have. No files are written.
struct Rehearsal {
  RunOutcome outcome;
  RunConfig config;  // its caps, fence and deadline: the real run's
};
Rehearsal rehearse(const Scenario& scenario, const std::optional<std::filesystem::path>& models,
                   const BackendOptions& real, const Interrupts& interrupts) {
  const std::unique_ptr<arcos::ServedWorld> world =
      session::make_served_world(load_robot_profile(scenario), 1, "bullet");
  arcos::ServerOptions so;
  so.lockstep = true;
  so.speed = 1000;  // a cap only: in lockstep the world waits for the client
  so.log = [](const std::string&) {};
  arcos::Server server(*world, so);
  const int port = server.listen_tcp(0, "127.0.0.1", 0);
  std::atomic<bool> quit{false};
  struct Joined {
    std::atomic<bool>& quit;
    std::thread th;
    ~Joined() {
      quit = true;
      th.join();
    }
  } serving{quit, std::thread([&] { server.run(quit); })};
  BackendOptions o = real;
  o.serial.clear();
  o.connect = "127.0.0.1:" + std::to_string(port);
  o.lockstep = true;
  o.dry_run = false;
  PreparedRun run = prepare_run(scenario, models, o);
  return {execute_runs({&run}, {}, nullptr, {interrupts.token(), {}, {}}).front(), run.config};
}

// What the rehearsal says the real run will do, on stderr.
void print_rehearsal(const Rehearsal& rehearsal) {
  const RunOutcome& r = rehearsal.outcome;
  const RunConfig& c = rehearsal.config;
  const Metrics& m = r.metrics;
  std::fprintf(stderr, "rehearsal on the simulated Pioneer (lockstep): %s at t = %.1f s\n",
               status_name(r.status), r.last_t);
  if (!r.error.empty()) std::fprintf(stderr, "  %s\n", r.error.c_str());
  std::fprintf(stderr, "  peak |v| sent %.3f m/s, peak |w| sent %.3f rad/s\n", m.peak_v_cmd,
               m.peak_w_cmd);
  std::fprintf(stderr, "  clamped by the caps for %.1f s (longest %.1f s from t = %.1f s)\n",
               m.clamped_time, m.longest_clamped, m.longest_clamped_from);
  if (c.fence && m.fence_margin)
    std::fprintf(stderr, "  fence %s: smallest margin %.2f m\n", format_fence(*c.fence).c_str(),
                 *m.fence_margin);
  else
    std::fprintf(stderr, "  no fence\n");
  std::fprintf(stderr, "  controller over its deadline of %g s: %zu times\n", c.deadline,
               m.deadline_misses);
}

// Asks on the terminal; true for y or yes.
bool confirm(const std::string& question) {
  std::fprintf(stderr, "%s [y/N] ", question.c_str());
  std::fflush(stderr);
  std::string answer;
  if (!std::getline(std::cin, answer)) return false;
  return answer == "y" || answer == "Y" || answer == "yes";
}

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

int run_command(const RunArgs& args) {
  Interrupts interrupts;  // before a real robot is connected and enabled
  RunArgs a = args;
  a.scenario = with_limit_flags(args);
  a.backend_options.safety = safety_flags(args);
  const Scenario scenario = naming_flags(
      a.scenario, [&] { return load_scenario(a.scenario.config, scenario_overrides(a.scenario)); });
  std::optional<std::filesystem::path> models;
  if (!a.models.empty()) models = a.models;
  const session::BackendKind& kind = session::backend_kind(scenario.backend);
  if ((!a.recording.video.empty() || !a.recording.snapshots.empty()) && !kind.world)
    throw std::runtime_error("--video/--snapshot: recording needs the simulated backend");
  if ((a.rehearse || a.yes) && !kind.real_robot)
    throw std::runtime_error("--rehearse: a rehearsal is for --backend arcos (this run is " +
                             scenario.backend + ")");
  if (a.rehearse && a.backend_options.dry_run)
    throw std::runtime_error("--rehearse: not with --dry-run (a dry run drives nothing)");
  if (a.rehearse && !a.yes && !stdin_is_terminal())
    throw std::runtime_error(
        "--rehearse: no terminal to confirm on; add --yes to drive the robot without asking");
  // Locked before a robot is connected: a folder another run holds refuses this one first.
  // Held to the end, plots included; a refused run leaves no folder it made.
  OutputFolder out(a.out, kDefaultOut);
  if (a.rehearse) {
    const Rehearsal rehearsal = naming_flags(
        a.scenario, [&] { return rehearse(scenario, models, a.backend_options, interrupts); });
    const RunOutcome& r = rehearsal.outcome;
    print_rehearsal(rehearsal);
    if (r.status == RunStatus::interrupted) return kExitInterrupted;
    if (r.status != RunStatus::complete)
      throw std::runtime_error("the rehearsal did not complete (" +
                               std::string(status_name(r.status)) +
                               "): the real robot is not connected");
    if (!a.yes && !confirm("Drive the real robot now?")) {
      std::fprintf(stderr, "tracklab: not confirmed: the real robot was not connected\n");
      return kExitDeclined;
    }
  }
  PreparedRun run =
      naming_flags(a.scenario, [&] { return prepare_run(scenario, models, a.backend_options); });
  // A robot that outlives the process must be stoppable from another thread (last_words).
  GuardedBackend* guarded = nullptr;
  if (kind.real_robot) {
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
    // From here to the robot's stop, a key on the terminal stops it as Ctrl-C does.
    const StopKey key(interrupts);
    if (key.active()) bar.set_hint("any key stops the robot");
    const Interrupts::Deadline deadline = interrupts.deadline([&] { last_words(guarded, a.out); });
    RunControl control = run_control(interrupts, bar);
    control.honoured = [&] { deadline.disarm(); };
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
  // Only caps the user set are warned about: a controller at the robot's own top speed was
  // always clamped there, by the backend.
  const CommandLimits& asked = run.scenario.limits;
  const bool capped = std::isfinite(asked.v_max) || std::isfinite(asked.w_max) ||
                      std::isfinite(asked.accel) || std::isfinite(asked.alpha);
  if (capped && m.longest_clamped > 1.0)
    std::fprintf(stderr,
                 "tracklab: warning: controller '%s' was held at the caps for %.1f s in a row "
                 "(from t = %.1f s; %.1f s in all): what it asked for is not what the robot got\n",
                 run.scenario.controller.name.c_str(), m.longest_clamped, m.longest_clamped_from,
                 m.clamped_time);
  if (outcome.status == RunStatus::interrupted) {
    std::fprintf(stderr, "tracklab: run interrupted at t = %.1f s; %s\n", outcome.last_t,
                 stopped.c_str());
    return kExitInterrupted;
  }
  if (outcome.status == RunStatus::fenced || outcome.status == RunStatus::overrun) {
    std::fprintf(stderr, "tracklab: %s; %s; the log up to this point is in %s\n",
                 outcome.error.c_str(), stopped.c_str(), a.out.c_str());
    return outcome.status == RunStatus::fenced ? kExitFenced : kExitOverrun;
  }
  if (outcome.status == RunStatus::failed)
    throw std::runtime_error(outcome.error + " (" + stopped + "; the log up to this point is in " +
                             a.out + ")");
  if (const auto errors = recording->figure_errors(); !errors.empty())
    throw std::runtime_error(errors.front() + " (the run completed; its log and metrics are in " +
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
  cmd->add_option("--max-v", a->max_v, "Cap on |v| sent, m/s (limits.max_v), on every backend")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--max-w", a->max_w, "Cap on |w| sent, rad/s (limits.max_w)")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--max-accel", a->max_accel,
                  "Cap on the command's change, m/s^2 (limits.max_accel)")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--max-alpha", a->max_alpha,
                  "Cap on the command's rotational change, rad/s^2 (limits.max_alpha)")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--soft-start", a->soft_start,
                  "Seconds over which the speed caps ramp from zero (default 1 on arcos, 0 "
                  "elsewhere)")
      ->check(number_in(0));
  cmd->add_option("--fence", a->fence,
                  "X0,Y0,X1,Y1: the box (m, log.csv's x, y) the robot must stay in, or none "
                  "(default on arcos: 1 m beyond the trajectory)");
  cmd->add_option("--deadline", a->deadline,
                  "Wall-clock seconds one controller compute may take (default T)")
      ->check(number_in(0, HUGE_VAL, true));
  cmd->add_option("--deadline-misses", a->backend_options.safety.deadline_misses,
                  "Computes over the deadline in a row that stop the robot (arcos; counted "
                  "elsewhere)")
      ->check(whole_number_in(1, 1000000))
      ->capture_default_str();
  cmd->add_flag("--rehearse", a->rehearse,
                "arcos: first run the same command against a simulated robot served here, say "
                "what the real run would do and ask before connecting");
  cmd->add_flag("--yes", a->yes, "arcos: with --rehearse, go ahead without asking");
  add_recording_options(*cmd, a->recording);
  cmd->callback([a] {
    run_guarded();  // a controller's exit() or _exit() must not end run with 0 and no outputs
    const int rc = run_command(*a);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace tracklab::cli
