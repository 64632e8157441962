// A command that runs controllers in its own process (run, compare, reproduce) must not exit 0
// without its outputs: a plugin may end the process itself (_exit(0), exit(0)) and no handler
// inside the process sees _exit. So the command runs in a child process, and the process the
// user started waits for it: the child says it finished by writing its exit code to a pipe just
// before it exits; a child that ends without saying so (or by a signal) is reported, never 0.
#pragma once

namespace tracklab::cli {

// Forks: returns in the child, which goes on with the command; the parent forwards SIGINT,
// SIGTERM, SIGHUP and SIGQUIT sent to it alone (kill PID) to the child, waits, and exits with
// the child's code, or 1 (or the child's signal) with the reason. Without fork or pipe the
// command goes on unguarded in this process.
void run_guarded();

// The command's exit code, told to the waiting parent; async-signal-safe, once per process
// (later calls do nothing), and nothing outside a guarded child.
void guarded_exit_code(int rc) noexcept;

}  // namespace tracklab::cli
