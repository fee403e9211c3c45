#pragma once
// The processes that share one evovox command: a single process, or the ranks of an MPI job
// (`mpirun -np N evovox ...`, `srun evovox ...`). MPI is used only when the build has it and the
// process was started by an MPI launcher (Open MPI's or a PMI/PMIx one such as Slurm's);
// otherwise, and in builds without MPI, the job is this one process and every command works as
// before.

#include <string>

namespace evovox::cluster {

class Job {
 public:
  // Starts MPI when launched under an MPI launcher (once per process; `argc`/`argv` as main's).
  // Ends it when destroyed. Throws std::runtime_error when MPI refuses to start with the thread
  // support the run queue needs.
  Job(int* argc, char*** argv);
  ~Job();
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool distributed() const { return size_ > 1; }
  // "MPI, rank r of n" or "one process": for progress lines and run summaries.
  std::string describe() const;

  // The largest of every rank's status (a run that failed anywhere fails the job); the value
  // itself without MPI. Collective.
  int combined_status(int status) const;
  // Waits until every rank arrives. Collective.
  void barrier() const;

  // The process's job, once constructed (nullptr before: a library used without the command).
  static const Job* current();

 private:
  bool mpi_ = false;
  int rank_ = 0;
  int size_ = 1;
};

// Whether the build has MPI.
bool built_with_mpi();

}  // namespace evovox::cluster
