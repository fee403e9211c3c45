#include "evovox/cluster/job.h"

#include <cstdlib>
#include <stdexcept>

#ifdef EVOVOX_WITH_MPI
#include <mpi.h>
#endif

namespace evovox::cluster {

namespace {

const Job* g_job = nullptr;

// Started by an MPI launcher: Open MPI's mpirun, or a PMI / PMIx one (Slurm's srun, Hydra).
bool launched_by_mpi() {
  for (const char* variable : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(variable) != nullptr) return true;
  }
  return false;
}

}  // namespace

bool built_with_mpi() {
#ifdef EVOVOX_WITH_MPI
  return true;
#else
  return false;
#endif
}

Job::Job(int* argc, char*** argv) {
#ifdef EVOVOX_WITH_MPI
  if (launched_by_mpi()) {
    // On rank 0 a helper thread calls MPI while the main thread computes (the run queue's
    // hand-out, the evaluation pool's feeder); the two never call MPI at the same time: the
    // main thread does only after joining the helper.
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
    if (provided < MPI_THREAD_SERIALIZED) {
      MPI_Finalize();
      throw std::runtime_error("MPI provides no MPI_THREAD_SERIALIZED support, which the run queue needs");
    }
    mpi_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
#else
  (void)argc;
  (void)argv;
#endif
  g_job = this;
}

Job::~Job() {
  g_job = nullptr;
#ifdef EVOVOX_WITH_MPI
  if (mpi_) MPI_Finalize();
#endif
}

std::string Job::describe() const {
  if (!distributed()) return "one process";
  return "MPI, rank " + std::to_string(rank_) + " of " + std::to_string(size_);
}

int Job::combined_status(int status) const {
#ifdef EVOVOX_WITH_MPI
  if (mpi_) {
    int combined = status;
    MPI_Allreduce(&status, &combined, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return combined;
  }
#endif
  return status;
}

void Job::barrier() const {
#ifdef EVOVOX_WITH_MPI
  if (mpi_) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

const Job* Job::current() { return g_job; }

}  // namespace evovox::cluster
