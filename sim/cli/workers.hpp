// Where a batch command's runs go: MPI ranks when started under mpirun (and built with MPI),
// threads otherwise. One place for `sweep` and `tune`, so both hand work out the same way and
// keep the MPI session alive exactly as long as the runner that uses it.
#pragma once

#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "sim/batch/sweep.hpp"
#ifdef TRACKLAB_WITH_MPI
#include "sim/batch/mpi_runner.hpp"
#endif

namespace tracklab::cli {

// The hidden command a worker process runs: sweep points, handed over the descriptor given
// (session::serve_point_process). Runs in processes of their own: a crash is that run's row.
inline constexpr const char* kWorkerCommand = "sweep-worker";
// This program with kWorkerCommand: PointOptions::worker.
std::vector<std::string> worker_command();

// The environment says this process is one of several ranks, whether or not MPI was built in.
bool under_mpirun();

class Workers {
 public:
  // Under mpirun, a rank other than 0 serves the points rank 0 hands it, here, until rank 0 is
  // done. Throws when started as several ranks by a tracklab built without MPI (`command` names
  // the command in the message).
  Workers(const std::string& command, unsigned jobs, std::stop_token stop);
  ~Workers();
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  // nullptr on a rank other than 0: its work is done once the constructor returns.
  session::PointRunner* runner() { return runner_.get(); }
  // Ends the runner early (rank 0 then releases the other ranks).
  void finish() { runner_.reset(); }

 private:
#ifdef TRACKLAB_WITH_MPI
  std::unique_ptr<session::mpi::Session>
      session_;  // declared first: outlives the runner that uses it
#endif
  std::unique_ptr<session::PointRunner> runner_;
};

}  // namespace tracklab::cli
