// What `run`, `compare`, `sweep` and `reproduce` share: a scenario turned into a backend, a
// controller and a reference; the run carried out until it ends or a stop is requested; its
// outputs written (log.csv, metrics.json, run.yaml) so that none looks complete unless the run was.
// Plain structs in, plain structs out: no terminal, no signals (the caller owns those).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <utility>
#include <vector>

#include "sim/core/atomic_file.hpp"
#include "sim/core/backend.hpp"
#include "sim/core/folder_lock.hpp"
#include "sim/experiment/controller_plugin.hpp"
#include "sim/experiment/safety.hpp"
#include "sim/experiment/scenario.hpp"
#include "sim/experiment/tracking_run.hpp"
#include "sim/experiment/trajectory.hpp"

namespace tracklab::session {

// "key=value" for a number, exact (shortest round-trip digits), for building --set overrides.
std::string set_number(const std::string& key, double value);

// How a caller watches long work and ends it early. A stop requested on `stop` ends every run at
// its next period as interrupted, robots stopped, outputs kept. `progress` is called from the
// calling thread with simulated seconds done and in all.
struct RunControl {
  std::stop_token stop;
  std::function<void(double done, double total)> progress;
  // Called once the loop has honoured `stop` (every robot stopped), before any file is written:
  // from then on the work is the loop's own, not a controller's that may never return.
  std::function<void()> honoured;
};

// The stops of a run that the scenario file does not carry; each unset one takes its backend's
// default (a real robot's are on, a simulation's off).
struct SafetyOptions {
  std::optional<double> soft_start;    // s: the caps ramp from 0 [1 on arcos, 0 elsewhere]
  std::optional<Fence> fence;          // m, log.csv's frame [arcos: the reference's extent + 1 m]
  bool no_fence = false;               // --fence none: no fence, even on arcos
  std::optional<double> deadline;      // s of wall time per compute [T]
  int deadline_misses = 3;             // in a row, to stop the robot
  std::optional<bool> deadline_stops;  // [on arcos only: a simulation's time waits for it]
};

// Options of the backend that the scenario file does not carry (hardware addresses).
struct BackendOptions {
  std::string serial;   // --serial DEVICE
  std::string connect;  // --connect HOST:PORT
  bool dry_run = false;
  bool lockstep = false;  // --lockstep: arcos against `tracklab serve --lockstep`
  std::optional<std::filesystem::path> models;  // --models FILE: --backend model's plant
  SafetyOptions safety;
};

// The FOPDT models of a run: from `models` (a `tracklab identify` YAML) or else the scenario's
// robot profile with its robot.models.* overrides. Throws naming the file and the key.
std::pair<RobotProfile::Fopdt, RobotProfile::Fopdt> load_models(
    const Scenario& scenario, const std::optional<std::filesystem::path>& models);

// A scenario made ready to run: every object the loop needs, configured. The reference and the
// controller must outlive the backend's use by a TrackingRun (declared in that order here).
struct PreparedRun {
  Scenario scenario;  // with the controller's parameters fully resolved
  std::unique_ptr<Backend> backend;
  std::unique_ptr<Controller> controller;
  std::unique_ptr<Trajectory> reference;
  RunConfig config;
  std::string provenance;  // run.yaml's provenance block (sim/session/run_notes.hpp)
};

// Makes the controller a scenario names; empty: Controller::load(name). Lets a caller supply a
// controller that is not a plugin file (the Python module's controllers).
using ControllerFactory = std::function<Controller(const std::string& name)>;

// Loads the plugin (through `factory` when given), fills the FOPDT model parameters from
// `models` (a `tracklab identify` YAML) or else the robot profile, builds the backend (connected,
// motors off), checks the period and the caps against it and configures the controller with the
// caps as its limits. The motors are enabled by execute_runs, after the output folders.
// With drop_undeclared, controller.<param> keys this plugin does not declare are left out (a
// comparison applies one scenario to plugins with different parameters).
PreparedRun prepare_run(const Scenario& scenario,
                        const std::optional<std::filesystem::path>& models,
                        const BackendOptions& backend_options = {}, bool drop_undeclared = false,
                        const ControllerFactory& factory = {});

struct RunOutcome {
  RunStatus status = RunStatus::running;
  std::string error;
  Metrics metrics;
  double last_t = 0;  // s, time of the last logged period
  // Why the stop could not be sent to the robot (a dead link); empty when it was.
  std::string stop_error;
};

// What execute_runs throws when some run's files could not be written (a full disk): the runs
// themselves ended, every robot stopped, and their outcomes are here for the caller to report.
class OutputError : public IoError {
 public:
  OutputError(const std::string& what, std::vector<RunOutcome> outcomes)
      : IoError(what), outcomes(std::move(outcomes)) {}
  std::vector<RunOutcome> outcomes;
};

class Recording;

// Runs side by side, one control period each in turn, to the end, to Ctrl-C or to a failure
// (a failed run stops its robot; the others go on). With `recording`, the periods pass through
// it so every robot appears in the same frames. Writes each run's log.csv, metrics.json and
// run.yaml into out_dirs[i] (none where it is empty), each folder locked (prepare_output_dir) for
// the whole call: the log streams to a temporary of its own and every file appears under its name
// only once the run has ended, whichever way it ended.
// The runs and the recording must outlive the call; nothing is kept after it returns.
std::vector<RunOutcome> execute_runs(const std::vector<PreparedRun*>& runs,
                                     const std::vector<std::filesystem::path>& out_dirs,
                                     Recording* recording = nullptr,
                                     const RunControl& control = {});

// Creates out_dir (and parents), checks it is writable and locks it for this process: every
// command that writes an output folder comes through here, so two runs never write into one
// folder. Throws naming it otherwise (another process's lock: with that process's PID). The
// folder stays locked while the returned lock (or another of this process on it) is held.
FolderLock prepare_output_dir(const std::filesystem::path& out_dir);

}  // namespace tracklab::session
