// Sweep points in worker processes (PointOptions::worker): the parent hands the job and the point
// over a socket and reads the row back; whatever the run does to its process (a segfault,
// exit(), abort, the OOM killer, a loop that never ends) costs that run's row only.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/batch/point_process.hpp"
#include "sim/batch/sweep.hpp"
#include "sim/core/format.hpp"

namespace tracklab::session {
namespace {

using Clock = std::chrono::steady_clock;

// One line of text with "\" and newlines escaped, and back.
std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '\\' ? "\\\\" : c == '\n' ? "\\n" : std::string(1, c);
  return out;
}

std::string unescape(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size()) {
      out += s[i + 1] == 'n' ? '\n' : s[i + 1];
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

// All of `data` to the socket (MSG_NOSIGNAL: a worker that died is an error, not SIGPIPE).
bool send_all(int fd, const std::string& data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::send(fd, data.data() + done, data.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::string signal_text(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  const char* what = sigdescr_np(sig);
  std::string s = "signal " + std::to_string(sig);
  if (abbrev) s += std::string(" (SIG") + abbrev + (what ? std::string(", ") + what : "") + ")";
  return s;
}

// Reaps `pid`, waiting at most until `until`; false if it has not ended by then.
bool reap(pid_t pid, int& status, Clock::time_point until) {
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return true;
    if (r < 0 && errno != EINTR) return true;  // not ours any more: nothing to wait for
    if (Clock::now() >= until) return false;
    ::usleep(2000);
  }
}

void kill_and_reap(pid_t pid, int& status) {
  ::kill(-pid, SIGKILL);  // its process group: whatever the plugin started goes too
  ::kill(pid, SIGKILL);
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
}

}  // namespace

std::string job_to_text(const SweepSpec& spec, const PointOptions& o) {
  std::string t;
  t += escape(o.models ? o.models->string() : "") + "\n";
  t += std::string(o.models ? "1" : "0") + "\n";
  t += escape(o.runs_dir.string()) + "\n";
  t += escape(o.keep) + "\n";
  t += format_number(o.diverged_position_error) + "\n";
  t += format_number(o.run_timeout) + "\n";
  t += std::to_string(o.worker.size()) + "\n";
  for (const std::string& arg : o.worker) t += escape(arg) + "\n";
  return t + to_yaml(spec);
}

void job_from_text(const std::string& text, SweepSpec& spec, PointOptions& o) {
  std::istringstream in(text);
  std::string models, has_models, runs_dir, keep, diverged, timeout, count, arg;
  std::getline(in, models);
  std::getline(in, has_models);
  std::getline(in, runs_dir);
  std::getline(in, keep);
  std::getline(in, diverged);
  std::getline(in, timeout);
  std::getline(in, count);
  if (has_models == "1") o.models = unescape(models);
  o.runs_dir = unescape(runs_dir);
  o.keep = unescape(keep);
  o.diverged_position_error = std::strtod(diverged.c_str(), nullptr);
  o.run_timeout = std::strtod(timeout.c_str(), nullptr);
  o.worker.clear();
  for (unsigned long n = std::strtoul(count.c_str(), nullptr, 10); n > 0 && std::getline(in, arg);
       --n)
    o.worker.push_back(unescape(arg));
  std::ostringstream rest;
  rest << in.rdbuf();
  spec = parse_sweep_spec(rest.str(), "the sweep handed to this process");
}

std::string point_to_text(std::size_t position, const SweepPoint& p) {
  std::string t = std::to_string(position) + "\n" + std::to_string(p.index) + "\n" +
                  escape(p.controller) + "\n" + std::to_string(p.grid_point) + "\n" +
                  std::to_string(p.sample) + "\n" + std::to_string(p.seed) + "\n";
  for (const auto& [k, v] : p.values) t += escape(k) + "\n" + escape(v) + "\n";
  return t;
}

std::size_t point_from_text(const std::string& text, SweepPoint& p) {
  std::istringstream in(text);
  std::string line;
  auto next = [&] {
    std::getline(in, line);
    return line;
  };
  const std::size_t position = std::strtoull(next().c_str(), nullptr, 10);
  p.index = std::strtoull(next().c_str(), nullptr, 10);
  p.controller = unescape(next());
  p.grid_point = std::strtoull(next().c_str(), nullptr, 10);
  p.sample = std::strtoull(next().c_str(), nullptr, 10);
  p.seed = std::strtoull(next().c_str(), nullptr, 10);
  p.values.clear();
  std::string key;
  while (std::getline(in, key)) {
    std::getline(in, line);
    p.values.emplace_back(unescape(key), unescape(line));
  }
  return position;
}

namespace {

// A frame on the socket: its length in decimal, a newline, then that many bytes. A worker serves
// points one frame at a time until its socket closes.
std::string frame(const std::string& text) {
  return std::to_string(text.size()) + "\n" + text;
}

// The first whole frame at the start of `buffer`, removed from it; nullopt while incomplete.
std::optional<std::string> take_frame(std::string& buffer) {
  const auto newline = buffer.find('\n');
  if (newline == std::string::npos) return std::nullopt;
  const std::size_t n = std::strtoull(buffer.c_str(), nullptr, 10);
  if (buffer.size() < newline + 1 + n) return std::nullopt;
  std::string text = buffer.substr(newline + 1, n);
  buffer.erase(0, newline + 1 + n);
  return text;
}

// This thread's worker process, kept from point to point (starting the program costs more than
// a short run) and started again when it died or was killed. It dies with its thread.
struct WorkerProcess {
  pid_t pid = -1;
  int fd = -1;
  std::vector<std::string> command;

  ~WorkerProcess() { close(); }
  // Closing the socket ends a healthy worker; one that does not end at once is killed.
  void close() {
    if (fd >= 0) ::close(fd);
    fd = -1;
    if (pid > 0) {
      int status = 0;
      if (!reap(pid, status, Clock::now() + std::chrono::seconds(1))) kill_and_reap(pid, status);
    }
    pid = -1;
  }
  void kill() {
    if (fd >= 0) ::close(fd);
    fd = -1;
    int status = 0;
    if (pid > 0) kill_and_reap(pid, status);
    pid = -1;
  }
  // Starts `worker`; false with `error` set when it cannot be.
  bool start(const std::vector<std::string>& worker, std::string& error) {
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
      error = std::string("cannot start the run's process: socketpair: ") + std::strerror(errno);
      return false;
    }
    // Everything the child needs is made before fork: between fork and exec it may only make
    // async-signal-safe calls (the other threads' locks are not in the child).
    std::vector<std::string> args = worker;
    args.push_back(std::to_string(fds[1]));
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    const pid_t child = ::fork();
    if (child == 0) {
      // Its own process group: a Ctrl-C at the terminal reaches the sweep, which then ends its
      // workers; and it dies with the thread that started it (a sweep killed with -9).
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      ::fcntl(fds[1], F_SETFD, 0);  // the one descriptor the worker keeps across exec
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    if (child < 0) {
      error = std::string("cannot start the run's process: fork: ") + std::strerror(errno);
      ::close(fds[0]);
      return false;
    }
    pid = child;
    fd = fds[0];
    command = worker;
    return true;
  }
};

thread_local WorkerProcess t_worker;

}  // namespace

SweepRow run_point_in_process(const SweepSpec& spec, const SweepPoint& point,
                              const PointOptions& options) {
  SweepRow row;
  row.point = point;
  row.status = "failed";
  PointOptions here = options;
  here.worker.clear();  // the worker runs the point itself
  here.run_timeout = 0;
  const std::string job = job_to_text(spec, here);
  const std::string message =
      frame(std::to_string(job.size()) + "\n" + job + point_to_text(0, point));

  WorkerProcess& w = t_worker;
  if (w.pid > 0 && w.command != options.worker) w.close();
  bool sent = false;
  for (int attempt = 0; attempt < 2 && !sent; ++attempt) {  // a worker found dead: a new one
    if (w.pid < 0 && !w.start(options.worker, row.error)) return row;
    sent = send_all(w.fd, message);
    if (!sent) w.kill();
  }
  if (!sent) {
    row.error = "cannot hand the run to its process " + options.worker.front();
    return row;
  }
  const auto start = Clock::now();
  const bool timed = options.run_timeout > 0;
  const auto deadline = start + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(timed ? options.run_timeout : 0));
  std::string buffer;
  enum class End { replied, closed, interrupted, timed_out } end = End::closed;
  std::optional<std::string> reply;
  for (;;) {
    if (options.stop.stop_requested()) {
      end = End::interrupted;
      break;
    }
    if (timed && Clock::now() >= deadline) {
      end = End::timed_out;
      break;
    }
    pollfd p{w.fd, POLLIN, 0};
    const int r = ::poll(&p, 1, 50);  // the stop and the deadline are checked this often
    if (r < 0 && errno != EINTR) break;
    if (r <= 0) continue;
    char buf[65536];
    const ssize_t n = ::recv(w.fd, buf, sizeof buf, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the worker closed its end: it died
    buffer.append(buf, static_cast<std::size_t>(n));
    if ((reply = take_frame(buffer))) {
      end = End::replied;
      break;
    }
  }
  if (end == End::replied) {
    try {
      return row_from_text(*reply, point);
    } catch (const std::exception& e) {
      w.kill();
      row.error = std::string("the run's process sent a row that does not read: ") + e.what();
      return row;
    }
  }
  if (end == End::interrupted || end == End::timed_out) {
    w.kill();
    if (end == End::interrupted) {
      row.status = "interrupted";
    } else {
      row.error = "timed out: the run took longer than --run-timeout " +
                  format_number(options.run_timeout) + " s and was killed";
    }
    return row;
  }
  // The socket closed without a row: the process ended; how, its status says.
  ::close(w.fd);
  w.fd = -1;
  int status = 0;
  if (!reap(w.pid, status, Clock::now() + std::chrono::seconds(5))) kill_and_reap(w.pid, status);
  w.pid = -1;
  if (WIFSIGNALED(status)) {
    row.error = "the run's process was killed by " + signal_text(WTERMSIG(status));
    if (WTERMSIG(status) == SIGKILL) row.error += " (out of memory, or killed from outside)";
  } else {
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    row.error = "the run's process exited with code " + std::to_string(code) +
                " before reporting its result";
    if (code == 127) row.error += " (127: " + options.worker.front() + " could not be started?)";
  }
  return row;
}

int serve_point_process(int fd) {
  std::string buffer;
  char buf[65536];
  for (;;) {
    std::optional<std::string> text = take_frame(buffer);
    if (!text) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) return 1;
      if (n == 0) return buffer.empty() ? 0 : 1;  // the sweep is done with this worker
      buffer.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    const auto newline = text->find('\n');
    if (newline == std::string::npos) return 1;
    const std::size_t length = std::strtoull(text->substr(0, newline).c_str(), nullptr, 10);
    if (newline + 1 + length > text->size()) return 1;
    SweepSpec spec;
    PointOptions options;
    SweepPoint point;
    job_from_text(text->substr(newline + 1, length), spec, options);
    point_from_text(text->substr(newline + 1 + length), point);
    const SweepRow row = run_point(spec, point, options);
    if (!send_all(fd, frame(row_to_text(row)))) return 1;
  }
}

}  // namespace tracklab::session
