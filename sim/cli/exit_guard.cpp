#include "sim/cli/exit_guard.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace tracklab::cli {

namespace {

std::atomic<int> g_token_fd{-1};  // the child's end of the pipe, until the code is written
pid_t g_child = -1;

extern "C" void forward(int sig, siginfo_t* info, void*) {
  // A signal from the terminal (Ctrl-C, a hangup) went to the whole foreground group: the child
  // has it already. One sent to this process alone is passed on.
  if (info && info->si_code == SI_KERNEL) return;
  if (g_child > 0) ::kill(g_child, sig);
}

}  // namespace

void guarded_exit_code(int rc) noexcept {
  const int fd = g_token_fd.exchange(-1);
  if (fd < 0) return;
  [[maybe_unused]] const ssize_t n = ::write(fd, &rc, sizeof rc);
  ::close(fd);
}

void run_guarded() {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return;
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (pid == 0) {
    ::close(fds[0]);
    // The waiting process killed (kill -9, a test's timeout): the command stops as on SIGTERM,
    // its robot stopped and what it can write written, instead of running on unwatched.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::raise(SIGTERM);
    g_token_fd = fds[1];
    return;
  }
  ::close(fds[1]);
  g_child = pid;
  struct sigaction sa {};
  sa.sa_sigaction = forward;
  sa.sa_flags = SA_SIGINFO | SA_RESTART;
  sigemptyset(&sa.sa_mask);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) {
    struct sigaction old {};
    ::sigaction(sig, nullptr, &old);
    if (old.sa_handler != SIG_IGN) ::sigaction(sig, &sa, nullptr);  // nohup stays nohup
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  // Non-blocking: a sweep's worker process may still hold the pipe's write end open.
  ::fcntl(fds[0], F_SETFL, ::fcntl(fds[0], F_GETFL) | O_NONBLOCK);
  int told = 0;
  const bool finished = ::read(fds[0], &told, sizeof told) == static_cast<ssize_t>(sizeof told);
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    std::fprintf(stderr, "tracklab: error: the command's process was killed by signal %d (%s)%s\n",
                 sig, strsignal(sig),
                 finished ? " after it had finished" : ": its outputs were not written");
    std::fflush(stderr);
    // The same end as the user would have seen unguarded: killed by that signal.
    ::signal(sig, SIG_DFL);
    ::raise(sig);
    ::_exit(128 + sig);
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 1;
  if (finished) ::_exit(code);
  std::fprintf(stderr,
               "tracklab: error: the command's process ended (exit code %d) before the command "
               "had finished (a controller calling exit() or _exit()?): its outputs were not "
               "written\n",
               code);
  std::fflush(stderr);
  ::_exit(1);
}

}  // namespace tracklab::cli
