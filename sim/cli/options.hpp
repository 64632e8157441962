// What the commands share at the edge: the recording flags, the flags that become scenario
// overrides, Ctrl-C as a stop request, and the terminal's progress bar.
#pragma once

#include <CLI/CLI.hpp>
#include <chrono>
#include <climits>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <stop_token>
#include <string>
#include <thread>
#include <vector>

#include "sim/session/recording.hpp"
#include "sim/session/run_session.hpp"

namespace tracklab::cli {

// A flag's value must be a number within [min, max] (`min_open`: > min). The message names
// what was expected in plain words: "expected a number > 0, got -1".
CLI::Validator number_in(double min, double max = HUGE_VAL, bool min_open = false);
// The same for a whole number (counts, seeds, pixels): "expected a whole number >= 1, got 2.5".
CLI::Validator whole_number_in(long long min, long long max = LLONG_MAX);
// Every numeric option of `app` and its subcommands that has no range of its own gets a check
// that its value is a number (a whole number for integer options): a typo reads "--v-step:
// expected a number, got 'abc'", not CLI11's conversion error.
void check_numeric_flags(CLI::App& app);
// A command-line parse error in the project's words (no CLI11 internals), for main's
// "tracklab: error: ..." line.
std::string parse_error_message(const CLI::ParseError& error);

// The help's layout for every command: "--duration S" with what S must be and its default in
// the description ("Seconds to run; a number > 0"), flags without type tags.
std::shared_ptr<CLI::Formatter> help_formatter();
// For a first argument that names no command: "did you mean run?" when one is close (at most two
// letters off), else the list of commands; empty when `word` is a command or an option.
std::string unknown_command_message(const CLI::App& app, const std::string& word);

// --video, --snapshot, --camera, --resolution, --fps, --no-plots.
void add_recording_options(CLI::App& cmd, session::RecordingOptions& options);

// The flags every run-like command has, which become --set overrides.
struct ScenarioFlags {
  std::string config, controller, trajectory, backend;
  double duration = 0;
  std::vector<std::string> set;
  std::vector<std::string> params;  // --params FILE (a tuned.yaml), repeatable
};
// `message` with the internal override of a flag (--set controller.name=X) named as the flag the
// user typed (--controller X, --trajectory Y); an error from the plugin host about the
// --controller plugin gets "--controller X: " in front.
std::string name_flags_in(const ScenarioFlags& flags, const std::string& message);
// Runs fn (loading a scenario, preparing a run) and rethrows its error through name_flags_in.
template <class F>
auto naming_flags(const ScenarioFlags& flags, F&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const std::exception& e) {
    const std::string named = name_flags_in(flags, e.what());
    if (named == e.what()) throw;
    throw std::runtime_error(named);
  }
}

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

// SIGINT, SIGTERM and SIGHUP, from construction on, request a stop on token(); the previous
// handlers come back on destruction. One at a time per process.
class Interrupts {
 public:
  Interrupts();
  ~Interrupts();
  Interrupts(const Interrupts&) = delete;
  Interrupts& operator=(const Interrupts&) = delete;
  std::stop_token token() const { return source_.get_token(); }
  bool requested() const { return source_.stop_requested(); }
  // A stop asked for by other means than a signal (the stop key), the same from then on.
  void request() { source_.request_stop(); }

  // How long work under a Deadline has to answer a stop request.
  static constexpr std::chrono::milliseconds kGrace{500};

  // While it lives, work that may never return (a plugin's compute() that spins or blocks) is
  // bounded: a stop request it has not answered within kGrace, or another signal after the first,
  // ends the process. `last_words` runs on the watcher thread (stop the robot, say what was
  // kept), then the process exits with 130 without unwinding: the stuck thread still holds
  // whatever it holds. Destroyed, it disarms. One at a time.
  class Deadline {
   public:
    explicit Deadline(const Interrupts* owner) : owner_(owner) {}
    ~Deadline() { disarm(); }
    // Early, once the work has answered the stop (RunControl::honoured): what is left is
    // writing files, which must not be cut short.
    void disarm() const;
    Deadline(const Deadline&) = delete;
    Deadline& operator=(const Deadline&) = delete;

   private:
    const Interrupts* owner_;
  };
  [[nodiscard]] Deadline deadline(std::function<void()> last_words) const;

 private:
  std::stop_source source_;
  mutable std::mutex mutex_;  // guards the deadline's state, shared with the watcher
  mutable std::function<void()> last_words_;
  mutable std::optional<std::chrono::steady_clock::time_point> armed_;  // when the Deadline began
  std::jthread watcher_;  // turns the handler's flag into a stop request (not signal-safe itself)
};

// On a terminal (stdin a tty), any key (space, q, Esc, ...) requests a stop on `interrupts`,
// as Ctrl-C does. The terminal is in raw mode (no echo, no line editing; Ctrl-C still a signal)
// from construction to destruction and restored then, whichever way the command ends. Not a
// terminal: nothing is read and active() is false.
class StopKey {
 public:
  explicit StopKey(Interrupts& interrupts);
  ~StopKey();
  StopKey(const StopKey&) = delete;
  StopKey& operator=(const StopKey&) = delete;
  bool active() const { return active_; }

 private:
  struct Saved;
  std::unique_ptr<Saved> saved_;  // the terminal's settings before raw mode
  bool active_ = false;
  std::jthread reader_;
};

// Whether stdin is a terminal a person can answer on.
bool stdin_is_terminal();

// A one-line progress bar on stderr when it is a terminal; otherwise a line every 10 % with
// `lines`, nothing without.
// A duration for people: "1:20", "2:03:10".
std::string clock_text(double seconds);

class ProgressBar {
 public:
  // `unit`: what done and total count ("s" of simulated time, "runs", "evaluations"). Without a
  // detail of the caller's, the bar shows the time left, from the pace so far.
  explicit ProgressBar(std::string label, bool lines = false, std::string unit = "s");
  ~ProgressBar();
  // done out of total, with `detail` (e.g. "3 failed, 1:20 left") after the bar.
  void update(double done, double total, const std::string& detail = {});
  // Said after the bar on every update on a terminal ("any key stops the robot").
  void set_hint(std::string hint) { hint_ = std::move(hint); }
  // As a session::RunControl::progress callback.
  auto callback() {
    return [this](double done, double total) { update(done, total); };
  }

 private:
  std::string label_, unit_, hint_;
  bool tty_, lines_;
  int last_ = -1;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// RunControl from Ctrl-C and a progress bar.
session::RunControl run_control(const Interrupts& interrupts, ProgressBar& bar);
// The same, for work under `deadline`: it is disarmed once the runs have honoured the stop, so
// only a controller that never returns is cut short, never the writing of the outputs.
session::RunControl run_control(const Interrupts& interrupts, ProgressBar& bar,
                                const Interrupts::Deadline& deadline);

// A command's --out folder, locked from before anything is connected or run until the command's
// last file (the report page included) is written. Destroyed without keep(): the lock goes, and
// the folder too if this command created it and left it empty (a refused command leaves nothing).
class OutputFolder {
 public:
  // `default_dir`: the command's default --out; a run into it that replaces an earlier one's
  // files says so once, on stderr.
  explicit OutputFolder(const std::filesystem::path& dir, const std::string& default_dir = {});
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  void keep() { keep_ = true; }        // the command got as far as writing outputs
  void release() { lock_.release(); }  // before removing what the command itself made

 private:
  std::filesystem::path dir_;
  bool created_, keep_ = false;
  FolderLock lock_;
};

}  // namespace tracklab::cli
