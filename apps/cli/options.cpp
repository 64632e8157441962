#include "apps/cli/options.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <stdexcept>

#include "session/params_file.hpp"

namespace tracklab::cli {

namespace {

// Written by the handler, read by the watcher thread: a lock-free atomic is signal-safe.
std::atomic<bool> g_signalled{false};
static_assert(std::atomic<bool>::is_always_lock_free);
struct sigaction g_old_int, g_old_term;

extern "C" void on_signal(int) {
  g_signalled.store(true);
}

}  // namespace

void add_recording_options(CLI::App& cmd, session::RecordingOptions& o) {
  cmd.add_option("--video", o.video, "Record an MP4 (H.264) of the run in simulated time");
  cmd.add_option("--snapshot", o.snapshots, "T:FILE.png - write the frame at simulated time T");
  cmd.add_option("--camera", o.camera,
                 "top-down | follow[:N] | chase[:N] | fixed:PX,PY,PZ:TX,TY,TZ")
      ->capture_default_str();
  cmd.add_option("--resolution", o.resolution, "Video and snapshot size, WxH (even numbers)")
      ->capture_default_str();
  cmd.add_option("--fps", o.fps, "Video frames per simulated second")->capture_default_str();
  cmd.add_flag("!--no-plots", o.plots, "Do not draw the figures beside the logs");
}

void add_scenario_flags(CLI::App& cmd, ScenarioFlags& f, bool controller) {
  cmd.add_option("--config", f.config, "Scenario YAML (worlds/*.yaml, or a run's run.yaml)")
      ->check(CLI::ExistingFile);
  if (controller) cmd.add_option("--controller", f.controller, "Controller plugin name or path");
  cmd.add_option("--trajectory", f.trajectory,
                 "square | circle | lemniscate | figure-eight | line | csv:FILE");
  cmd.add_option("--duration", f.duration, "Seconds to run (default: one lap)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--params", f.params,
                 "Controller parameters from a file (tune's tuned.yaml), before --set; repeatable "
                 "for several controllers")
      ->check(CLI::ExistingFile);
  cmd.add_option("--set", f.set, "Override a scenario key: a.b=value (repeatable)");
}

namespace {

std::vector<std::string> flag_overrides(const ScenarioFlags& f) {
  if (std::isnan(f.duration)) throw std::runtime_error("--duration: expected a number of seconds");
  std::vector<std::string> o;
  if (!f.controller.empty()) o.push_back("controller.name=" + f.controller);
  if (!f.trajectory.empty()) o.push_back("trajectory.name=" + f.trajectory);
  if (f.duration > 0) o.push_back(session::set_number("duration", f.duration));
  if (!f.backend.empty()) o.push_back("backend=" + f.backend);
  return o;
}

}  // namespace

std::vector<std::string> scenario_overrides(const ScenarioFlags& f) {
  std::vector<std::string> o = flag_overrides(f);
  if (!f.params.empty()) {
    // The run's controller, as the config, the flags and --set make it (a cheap YAML read).
    std::vector<std::string> all = o;
    all.insert(all.end(), f.set.begin(), f.set.end());
    const std::string controller = load_scenario(f.config, all).controller.name;
    for (const std::string& file : f.params) {
      const session::ParamsFile p = session::load_params_file(file);
      session::check_params_controller(p, controller);
      const auto po = session::params_overrides(p);
      o.insert(o.end(), po.begin(), po.end());
    }
  }
  o.insert(o.end(), f.set.begin(), f.set.end());
  return o;
}

std::vector<std::string> scenario_overrides(
    const ScenarioFlags& f, std::map<std::string, ControllerParams>& per_controller) {
  std::vector<std::string> o = flag_overrides(f);
  o.insert(o.end(), f.set.begin(), f.set.end());
  for (const std::string& file : f.params) {
    const session::ParamsFile p = session::load_params_file(file);
    if (per_controller.count(p.controller))
      throw std::runtime_error("--params " + file + ": a second file for '" + p.controller + "'");
    ControllerParams& values = per_controller[p.controller];
    for (const auto& [k, v] : p.values) values[k] = v;
  }
  // An explicit --set controller.<k> comes after the files, so it wins.
  for (const std::string& s : f.set)
    if (s.rfind("controller.", 0) == 0 && s.find('=') != std::string::npos)
      for (auto& [_, values] : per_controller) values.erase(s.substr(11, s.find('=') - 11));
  return o;
}

Interrupts::Interrupts() {
  g_signalled.store(false);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
  watcher_ = std::jthread([this](std::stop_token self) {
    while (!self.stop_requested()) {
      if (g_signalled.load()) {
        source_.request_stop();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });
}

Interrupts::~Interrupts() {
  watcher_.request_stop();
  watcher_.join();
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

ProgressBar::ProgressBar(std::string label, bool lines)
    : label_(std::move(label)), tty_(::isatty(STDERR_FILENO) == 1), lines_(lines) {}

ProgressBar::~ProgressBar() {
  if (tty_ && last_ >= 0) std::fputs("\n", stderr);
}

void ProgressBar::update(double done, double total, const std::string& detail) {
  if (!(total > 0)) return;
  const double f = std::min(1.0, std::max(0.0, done / total));
  if (!tty_) {
    if (!lines_) return;
    // Not a terminal (a log, CI): one line per 10 %, so long work still shows it is alive.
    const int tenth = static_cast<int>(f * 10);
    if (tenth == last_) return;
    last_ = tenth;
    std::fprintf(stderr, "%s: %d%% (%g / %g)%s%s\n", label_.c_str(), tenth * 10, done, total,
                 detail.empty() ? "" : ", ", detail.c_str());
    return;
  }
  const int width = 30;
  const int filled = static_cast<int>(width * f);
  if (filled == last_ && detail.empty()) return;
  last_ = filled;
  std::fprintf(stderr, "\r%-16s [%-*s] %g / %g %s\033[K", label_.c_str(), width,
               std::string(filled, '#').c_str(), done, total, detail.c_str());
  std::fflush(stderr);
}

session::RunControl run_control(const Interrupts& interrupts, ProgressBar& bar) {
  return {interrupts.token(), bar.callback()};
}

}  // namespace tracklab::cli
