#include "sim/cli/options.hpp"

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "sim/cli/exit_guard.hpp"
#include "sim/core/edit_distance.hpp"
#include "sim/session/params_file.hpp"

namespace tracklab::cli {

namespace {

// Written by the handler, read by the watcher thread: a lock-free atomic is signal-safe. Counts
// the signals: a second one while a Deadline is armed ends the process at once.
std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free);
struct sigaction g_old_int, g_old_term, g_old_hup;

extern "C" void on_signal(int) {
  g_signals.fetch_add(1);
}

}  // namespace

namespace {

constexpr const char* kNumberCheck = "tracklab-number";  // the name of number_in's validators

std::string bound(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

// "a number >= 0", "a number > 0", "a number from 1 to 64", "a whole number >= 1".
std::string expected(const char* what, double min, double max, bool min_open) {
  std::string e = std::string("expected ") + what;
  const bool low = min > -HUGE_VAL && min != double(LLONG_MIN),
             high = max < HUGE_VAL && max != double(LLONG_MAX);
  if (low && high && !min_open) return e + " from " + bound(min) + " to " + bound(max);
  if (low) e += std::string(min_open ? " > " : " \u2265 ") + bound(min);
  if (high) e += std::string(low ? " and" : "") + " \u2264 " + bound(max);
  return e;
}

std::optional<double> parse_double(const std::string& text) {
  double v = 0;
  const char* b = text.data();
  const char* e = b + text.size();
  if (b != e && *b == '+') ++b;
  const auto [end, ec] = std::from_chars(b, e, v);
  if (b == e || ec != std::errc() || end != e) return std::nullopt;
  return v;
}

}  // namespace

CLI::Validator number_in(double min, double max, bool min_open) {
  const std::string want = expected("a number", min, max, min_open);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const auto v = parse_double(text);
        if (!v || !std::isfinite(*v) || *v < min || *v > max || (min_open && *v == min))
          return want + ", got " + text;
        return {};
      },
      want.substr(9), kNumberCheck);
}

CLI::Validator whole_number_in(long long min, long long max) {
  const std::string want = expected("a whole number", double(min), double(max), false);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        long long v = 0;
        const char* b = text.data();
        const char* e = b + text.size();
        if (b != e && *b == '+') ++b;
        const auto [end, ec] = std::from_chars(b, e, v);
        if (b == e || ec != std::errc() || end != e || v < min || v > max)
          return want + ", got " + text;
        return {};
      },
      want.substr(9), kNumberCheck);
}

void check_numeric_flags(CLI::App& app) {
  for (CLI::Option* o : app.get_options()) {
    const std::string type = o->get_type_name();
    // A range check added by the command already says what it expects.
    try {
      o->get_validator(kNumberCheck);
      continue;
    } catch (const CLI::OptionNotFound&) {
    }
    if (type == "FLOAT")
      o->check(number_in(-HUGE_VAL));
    else if (type == "INT")
      o->check(whole_number_in(LLONG_MIN));
    else if (type == "UINT")
      o->check(whole_number_in(0));
  }
  for (CLI::App* sub : app.get_subcommands({})) check_numeric_flags(*sub);
}

std::string parse_error_message(const CLI::ParseError& e) {
  std::string what = e.what();
  // CLI11's wording for a value it could not convert: "Could not convert: --fps = abc".
  const std::string prefix = "Could not convert: ";
  if (what.starts_with(prefix)) {
    what.erase(0, prefix.size());
    const auto eq = what.find(" = ");
    if (eq != std::string::npos)
      return what.substr(0, eq) + ": expected a number, got '" + what.substr(eq + 3) + "'";
  }
  return what;
}

namespace {

class HelpFormatter : public CLI::Formatter {
 public:
  HelpFormatter() { column_width(32); }

  // "-h,--help", never CLI11's "{false}" default-value tag on a negated flag.
  std::string make_option_name(const CLI::Option* opt, bool positional) const override {
    std::string name = CLI::Formatter::make_option_name(opt, positional);
    for (auto open = name.find('{'); open != std::string::npos; open = name.find('{')) {
      const auto close = name.find('}', open);
      name.erase(open, close == std::string::npos ? std::string::npos : close - open + 1);
    }
    return name;
  }

  // " NAME" for an option that takes a value (" NAME ..." when repeatable); nothing for a flag.
  std::string make_option_opts(const CLI::Option* opt) const override {
    if (takes_no_value(opt)) return {};
    std::string out = " " + value_name(opt);
    if (opt->get_expected_max() == CLI::detail::expected_max_vector_size) out += " ...";
    if (opt->get_required()) out += " (required)";
    return out;
  }

  // The description, then what the value must be and its default, in words.
  std::string make_option_desc(const CLI::Option* opt) const override {
    std::string d = opt->get_description();
    if (takes_no_value(opt)) return d;
    const std::string must = checks(opt);
    if (!must.empty() && must != "FILE" && must != "DIR") d += "; " + must;
    if (!opt->get_default_str().empty()) d += " (default " + opt->get_default_str() + ")";
    return d;
  }

 private:
  // A flag (--dry-run, --help): CLI11 gives it no type name.
  static bool takes_no_value(const CLI::Option* opt) {
    return opt->get_type_size() == 0 || opt->get_type_name().empty();
  }
  // What the validators say ("a number > 0", "FILE"), from CLI11's TYPE:CHECK label.
  static std::string checks(const CLI::Option* opt) {
    const std::string t = opt->get_type_name();
    const auto colon = t.find(':');
    return colon == std::string::npos ? std::string() : t.substr(colon + 1);
  }
  // FILE or DIR for a path, else the long name in capitals: --duration DURATION, --out OUT.
  static std::string value_name(const CLI::Option* opt) {
    const std::string must = checks(opt);
    if (must == "FILE" || must == "DIR") return must;
    std::string name = opt->get_lnames().empty() ? opt->get_name() : opt->get_lnames().front();
    if (const auto dash = name.rfind('-'); name.size() > 10 && dash != std::string::npos)
      name = name.substr(dash + 1);
    for (char& c : name) c = c == '-' ? '_' : static_cast<char>(std::toupper(c));
    return name;
  }
};

}  // namespace

std::shared_ptr<CLI::Formatter> help_formatter() {
  return std::make_shared<HelpFormatter>();
}

std::string unknown_command_message(const CLI::App& app, const std::string& word) {
  if (word.empty() || word.front() == '-') return {};
  std::string best, all;
  std::size_t best_distance = 3;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::string& name = sub->get_name();
    if (name == word) return {};
    all += (all.empty() ? "" : ", ") + name;
    if (const std::size_t d = edit_distance(word, name); d < best_distance)
      best = name, best_distance = d;
  }
  if (!best.empty()) return "'" + word + "' is not a command; did you mean " + best + "?";
  return "'" + word + "' is not a command (expected one of " + all + ")";
}

std::string name_flags_in(const ScenarioFlags& f, const std::string& message) {
  std::string m = message;
  auto rename = [&](const std::string& key, const std::string& value, const std::string& flag) {
    if (value.empty()) return;
    for (const std::string& internal :
         {"--set " + key + "=" + value + ": " + key, "--set " + key + "=" + value}) {
      for (auto at = m.find(internal); at != std::string::npos; at = m.find(internal))
        m.replace(at, internal.size(), flag + " " + value);
    }
  };
  rename("controller.name", f.controller, "--controller");
  rename("trajectory.name", f.trajectory, "--trajectory");
  // The plugin host names the plugin but not where it was asked for.
  if (!f.controller.empty() && m.find("--controller") == std::string::npos &&
      (m.starts_with("controller '" + f.controller + "'") || m.starts_with("controller file ")))
    m = "--controller " + f.controller + ": " + m;
  return m;
}

void add_recording_options(CLI::App& cmd, session::RecordingOptions& o) {
  cmd.add_option("--video", o.video, "Record an MP4 (H.264) of the run in simulated time");
  cmd.add_option("--snapshot", o.snapshots,
                 "T:FILE.png or T:FILE.jpg - write the frame at simulated time T");
  cmd.add_option("--camera", o.camera,
                 "top-down | follow[:N] | chase[:N] | fixed:PX,PY,PZ:TX,TY,TZ")
      ->capture_default_str();
  cmd.add_option("--resolution", o.resolution, "Video and snapshot size, WxH (even numbers)")
      ->capture_default_str();
  cmd.add_option("--fps", o.fps, "Video frames per simulated second")
      ->check(whole_number_in(1, 1000))
      ->capture_default_str();
  cmd.add_flag("!--no-plots", o.plots, "Do not draw the figures beside the logs");
  // The camera, size and rate of a recording that is not made would be dropped unsaid.
  cmd.parse_complete_callback([&cmd, &o] {
    if (!o.video.empty() || !o.snapshots.empty()) return;
    for (const char* flag : {"--camera", "--resolution", "--fps"})
      if (cmd.count(flag) > 0)
        throw CLI::ValidationError(std::string(flag) +
                                   ": only with --video FILE.mp4 or --snapshot T:FILE (nothing "
                                   "is recorded without them)");
  });
}

void add_scenario_flags(CLI::App& cmd, ScenarioFlags& f, bool controller) {
  cmd.add_option("--config", f.config, "Scenario YAML (worlds/*.yaml, or a run's run.yaml)")
      ->check(CLI::ExistingFile);
  if (controller) cmd.add_option("--controller", f.controller, "Controller plugin name or path");
  cmd.add_option("--trajectory", f.trajectory,
                 "square | circle | lemniscate | figure-eight | line | csv:FILE");
  cmd.add_option("--duration", f.duration, "Seconds to run (default: one lap)")
      ->check(number_in(0, HUGE_VAL, true));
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
  g_signals.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
  // A closed terminal or ssh session (SIGHUP) must stop the robot and keep the outputs too,
  // unless the user asked for the run to outlive it (nohup, or a parent that ignores SIGHUP).
  sigaction(SIGHUP, nullptr, &g_old_hup);
  if (g_old_hup.sa_handler != SIG_IGN) sigaction(SIGHUP, &sa, nullptr);
  watcher_ = std::jthread([this](std::stop_token self) {
    using clock = std::chrono::steady_clock;
    std::optional<clock::time_point> signalled;
    int first = 0;  // the signal count when the stop was requested
    while (!self.stop_requested()) {
      const int n = g_signals.load();
      if (n > 0 && !signalled) {
        source_.request_stop();
        signalled = clock::now();
        first = n;
      }
      if (signalled) {
        const std::lock_guard lock(mutex_);
        // The grace runs from the signal, or from the Deadline's start when the signal came first.
        if (armed_ && (n > first || clock::now() - std::max(*signalled, *armed_) >= kGrace)) {
          std::fprintf(stderr,
                       "tracklab: %s: the controller has not returned; ending the process\n",
                       n > first ? "interrupted again"
                                 : "the work did not stop within 0.5 s of the interrupt");
          if (last_words_) last_words_();
          std::fflush(stdout);
          std::fflush(stderr);
          guarded_exit_code(130);  // an end of the command's own choosing
          ::_exit(130);
        }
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
  sigaction(SIGHUP, &g_old_hup, nullptr);
}

struct StopKey::Saved {
  termios settings;
};

bool stdin_is_terminal() {
  return ::isatty(STDIN_FILENO) == 1;
}

StopKey::StopKey(Interrupts& interrupts) {
  if (!stdin_is_terminal()) return;
  saved_ = std::make_unique<Saved>();
  if (::tcgetattr(STDIN_FILENO, &saved_->settings) != 0) return;
  termios raw = saved_->settings;
  // Each key as it is pressed, unechoed; ISIG stays, so Ctrl-C is still SIGINT.
  raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
  raw.c_cc[VMIN] = 1;
  raw.c_cc[VTIME] = 0;
  if (::tcsetattr(STDIN_FILENO, TCSANOW, &raw) != 0) return;
  active_ = true;
  reader_ = std::jthread([&interrupts](std::stop_token self) {
    while (!self.stop_requested()) {
      pollfd p{STDIN_FILENO, POLLIN, 0};
      const int n = ::poll(&p, 1, 50);
      if (n < 0 && errno != EINTR) return;
      if (n <= 0) continue;
      if (p.revents & (POLLHUP | POLLERR | POLLNVAL)) return;  // no terminal any more
      char c = 0;
      if (::read(STDIN_FILENO, &c, 1) == 1) {
        interrupts.request();
        return;
      }
    }
  });
}

StopKey::~StopKey() {
  if (reader_.joinable()) {
    reader_.request_stop();
    reader_.join();
  }
  if (active_) ::tcsetattr(STDIN_FILENO, TCSANOW, &saved_->settings);
}

std::string clock_text(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

ProgressBar::ProgressBar(std::string label, bool lines, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      tty_(::isatty(STDERR_FILENO) == 1),
      lines_(lines) {}

Interrupts::Deadline Interrupts::deadline(std::function<void()> last_words) const {
  const std::lock_guard lock(mutex_);
  last_words_ = std::move(last_words);
  armed_ = std::chrono::steady_clock::now();
  return Deadline(this);
}

void Interrupts::Deadline::disarm() const {
  const std::lock_guard lock(owner_->mutex_);
  owner_->armed_.reset();
  owner_->last_words_ = nullptr;
}

ProgressBar::~ProgressBar() {
  if (tty_ && last_ >= 0) std::fputs("\n", stderr);
}

void ProgressBar::update(double done, double total, const std::string& given) {
  if (!(total > 0)) return;
  const double f = std::min(1.0, std::max(0.0, done / total));
  std::string detail = given;
  if (detail.empty() && f > 0 && f < 1) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    detail = clock_text(elapsed * (1 - f) / f) + " left";
  }
  char amount[96];
  if (unit_ == "s")  // simulated seconds, to a tenth: "83.8 / 83.8 s"
    std::snprintf(amount, sizeof amount, "%.1f / %.1f s", done, total);
  else
    std::snprintf(amount, sizeof amount, "%g / %g %s", done, total, unit_.c_str());
  if (!tty_) {
    if (!lines_) return;
    // Not a terminal (a log, CI): one line per 10 %, so long work still shows it is alive.
    const int tenth = static_cast<int>(f * 10);
    if (tenth == last_) return;
    last_ = tenth;
    std::fprintf(stderr, "%s: %d%% (%s)%s%s\n", label_.c_str(), tenth * 10, amount,
                 detail.empty() ? "" : ", ", detail.c_str());
    return;
  }
  const int width = 30;
  const int filled = static_cast<int>(width * f);
  if (filled == last_ && given.empty()) return;
  last_ = filled;
  std::string said = detail;
  if (!hint_.empty()) said += (said.empty() ? "" : ", ") + hint_;
  std::fprintf(stderr, "\r%-16s [%-*s] %s %s\033[K", label_.c_str(), width,
               std::string(filled, '#').c_str(), amount, said.c_str());
  std::fflush(stderr);
}

OutputFolder::OutputFolder(const std::filesystem::path& dir, const std::string& default_dir)
    : dir_(dir), created_(!std::filesystem::exists(dir)), lock_(session::prepare_output_dir(dir)) {
  std::error_code ec;
  if (!created_ && !default_dir.empty() && dir == default_dir &&
      !std::filesystem::is_empty(dir, ec) && !ec)
    std::fprintf(stderr,
                 "tracklab: note: %s (the default --out) holds an earlier run; its files are "
                 "replaced (give --out DIR to keep it)\n",
                 default_dir.c_str());
}

OutputFolder::~OutputFolder() {
  if (keep_) return;
  lock_.release();  // its file goes with it
  std::error_code ec;
  if (created_ && std::filesystem::is_empty(dir_, ec)) std::filesystem::remove(dir_, ec);
}

session::RunControl run_control(const Interrupts& interrupts, ProgressBar& bar) {
  return {interrupts.token(), bar.callback(), {}};
}

session::RunControl run_control(const Interrupts& interrupts, ProgressBar& bar,
                                const Interrupts::Deadline& deadline) {
  return {interrupts.token(), bar.callback(), [&deadline] { deadline.disarm(); }};
}

}  // namespace tracklab::cli
