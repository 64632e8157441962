// A sweep over MPI ranks (Open MPI; built only when CMake finds MPI, TRACKLAB_WITH_MPI). Every
// rank runs the same command line. Rank 0 validates, writes every output and hands point indices
// out one at a time on request (runs differ in length), running points on its own threads too;
// the other ranks serve points on `jobs` threads each until rank 0 releases them. Only each
// rank's main thread calls MPI (MPI_THREAD_FUNNELED).
#pragma once

#include <memory>
#include <stop_token>

#include "sim/batch/sweep.hpp"

namespace tracklab::session::mpi {

// MPI_Init_thread on construction, MPI_Finalize on destruction; one per process.
class Session {
 public:
  Session();
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

// Rank 0's runner: each run() hands its points to every rank and to `jobs` threads of its own
// (0: one per core). Its destruction releases the other ranks from serve().
// With `worker`, every rank runs its points in worker processes (PointOptions::worker).
std::unique_ptr<PointRunner> make_rank0_runner(const Session& session, unsigned jobs,
                                               std::vector<std::string> worker = {});

// Ranks > 0: runs the points rank 0 hands out, on `jobs` threads, for every run() of its
// runner, until that runner is destroyed. A stop ends the local runs and asks for no more.
void serve(const Session& session, unsigned jobs, std::stop_token stop);

}  // namespace tracklab::session::mpi
