// What the commands share at the edge: the recording flags, the flags that become scenario
// overrides, Ctrl-C as a stop request, and the terminal's progress bar.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "session/recording.hpp"
#include "session/run_session.hpp"

namespace tracklab::cli {

// --video, --snapshot, --camera, --resolution, --fps, --no-plots.
void add_recording_options(CLI::App& cmd, session::RecordingOptions& options);

// The flags every run-like command has, which become --set overrides.
struct ScenarioFlags {
  std::string config, controller, trajectory, backend;
  double duration = 0;
  std::vector<std::string> set;
  std::vector<std::string> params;  // --params FILE (a tuned.yaml), repeatable
};
// Adds --config, --trajectory, --duration, --params and --set (and --controller when
// `controller`).
void add_scenario_flags(CLI::App& cmd, ScenarioFlags& flags, bool controller);
// The flags as overrides "key=value": the --params files' values, then the explicit --set ones.
// Each params file must be for the run's controller (--controller, or the one the config and
// --set give). Throws on a NaN duration or a params file for another controller.
std::vector<std::string> scenario_overrides(const ScenarioFlags& flags);
// The same without the params files, and those read, for a command that applies each file only
// to its own controller (compare, reproduce). Throws on two files for one controller.
std::vector<std::string> scenario_overrides(
    const ScenarioFlags& flags, std::map<std::string, ControllerParams>& per_controller);

// SIGINT and SIGTERM, from construction on, request a stop on token(); the previous handlers
// come back on destruction. One at a time per process.
class Interrupts {
 public:
  Interrupts();
  ~Interrupts();
  Interrupts(const Interrupts&) = delete;
  Interrupts& operator=(const Interrupts&) = delete;
  std::stop_token token() const { return source_.get_token(); }
  bool requested() const { return source_.stop_requested(); }

 private:
  std::stop_source source_;
  std::jthread watcher_;  // turns the handler's flag into a stop request (not signal-safe itself)
};

// A one-line progress bar on stderr when it is a terminal; otherwise a line every 10 % with
// `lines`, nothing without.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label, bool lines = false);
  ~ProgressBar();
  // done out of total, with `detail` (e.g. "3 failed, 1:20 left") after the bar.
  void update(double done, double total, const std::string& detail = {});
  // As a session::RunControl::progress callback.
  auto callback() {
    return [this](double done, double total) { update(done, total); };
  }

 private:
  std::string label_;
  bool tty_, lines_;
  int last_ = -1;
};

// RunControl from Ctrl-C and a progress bar.
session::RunControl run_control(const Interrupts& interrupts, ProgressBar& bar);

}  // namespace tracklab::cli
