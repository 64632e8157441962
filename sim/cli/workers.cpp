#include "sim/cli/workers.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

namespace tracklab::cli {

bool under_mpirun() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "SLURM_NTASKS"}) {
    const char* v = std::getenv(name);
    if (v && std::strtol(v, nullptr, 10) > 1) return true;
  }
  return false;
}

std::vector<std::string> worker_command() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this program (/proc/self/exe): " + ec.message());
  return {self.string(), kWorkerCommand};
}

Workers::Workers(const std::string& command, unsigned jobs, std::stop_token stop) {
#ifdef TRACKLAB_WITH_MPI
  (void)command;  // only the refusal below names it
  if (under_mpirun()) {
    session_ = std::make_unique<session::mpi::Session>();
    if (session_->rank() > 0) {
      session::mpi::serve(*session_, jobs, stop);
      return;
    }
    // Before anything can be refused, so that a refusal still releases the other ranks.
    runner_ = session::mpi::make_rank0_runner(*session_, jobs, worker_command());
    return;
  }
#else
  (void)stop;
  if (under_mpirun())
    throw std::runtime_error(command +
                             ": started as one of several MPI ranks, but this tracklab was built "
                             "without MPI (install libopenmpi-dev and rebuild); every rank would "
                             "run the whole " +
                             command);
#endif
  runner_ = session::make_thread_runner(jobs, worker_command());
}

Workers::~Workers() = default;

}  // namespace tracklab::cli
