// A child process (no shell) whose stdout and stderr the test reads line by line while it runs:
// wait for a line, send a signal, wait for the exit, each under a deadline.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

namespace tracklab::test {

class Process {
 public:
  using Clock = std::chrono::steady_clock;
  // Starts argv[0] with argv[1..]; SIGHUP ignored in the child when `ignore_hup` (as nohup).
  explicit Process(const std::vector<std::string>& argv, bool ignore_hup = false) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork");
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::dup2(fds[1], STDERR_FILENO);
      ::close(fds[0]);
      ::close(fds[1]);
      if (ignore_hup) ::signal(SIGHUP, SIG_IGN);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = fds[0];
    ::fcntl(out_, F_SETFL, ::fcntl(out_, F_GETFL) | O_NONBLOCK);
  }
  ~Process() {
    if (pid_ > 0 && status_ == kRunning) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(out_);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  // Reads output until `re` matches a line not matched before or `limit` passes; the match, or
  // empty.
  std::smatch wait_for(const std::regex& re, std::chrono::milliseconds limit) {
    const auto end = Clock::now() + limit;
    for (;;) {
      std::size_t nl;
      while ((nl = buffer_.find('\n', scanned_)) != std::string::npos) {
        line_ = buffer_.substr(scanned_, nl - scanned_);
        scanned_ = nl + 1;
        std::smatch m;
        if (std::regex_search(line_, m, re)) return m;
      }
      if (Clock::now() > end || eof_) return {};
      read_some(end);
    }
  }
  // Sends `sig` and waits for the exit: the exit code, 128 + N if killed by signal N, -1 if it
  // did not end within `limit`.
  int signal_and_wait(int sig, std::chrono::milliseconds limit = std::chrono::seconds(30)) {
    ::kill(pid_, sig);
    return wait_exit(limit);
  }
  int wait_exit(std::chrono::milliseconds limit) {
    const auto end = Clock::now() + limit;
    int st = 0;
    while (::waitpid(pid_, &st, WNOHANG) == 0) {
      if (Clock::now() > end) return -1;
      read_some(Clock::now() + std::chrono::milliseconds(10));
    }
    while (read_some(Clock::now() + std::chrono::milliseconds(10))) {
    }
    signalled_ = WIFSIGNALED(st);
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return status_;
  }
  bool killed_by_signal() const { return signalled_; }  // after wait_exit
  // Everything read so far (call wait_for or wait_exit to read more).
  const std::string& output() const { return buffer_; }

 private:
  static constexpr int kRunning = -1000;
  bool read_some(Clock::time_point end) {
    pollfd p{out_, POLLIN, 0};
    auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
    if (::poll(&p, 1, static_cast<int>(std::max<long long>(ms, 0))) <= 0) return false;
    char buf[4096];
    ssize_t n = ::read(out_, buf, sizeof buf);
    if (n <= 0) {
      eof_ = n == 0;  // every writer gone: the child has exited
      return false;
    }
    buffer_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  pid_t pid_ = -1;
  int out_ = -1;
  int status_ = kRunning;
  bool signalled_ = false, eof_ = false;
  std::string buffer_, line_;
  std::size_t scanned_ = 0;
};

}  // namespace tracklab::test
