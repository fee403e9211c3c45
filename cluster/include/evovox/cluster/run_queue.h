#pragma once
// Which of `count` independent runs (`--runs K`) each process of a job does: handed out one at a
// time, in order, to whichever process asks first, so that a process that finishes early takes
// the next run (dynamic assignment: runs differ in cost). In one process: 0, 1, ..., count - 1.
// Across MPI ranks, rank 0 hands them out from a thread while it runs its own share.
//
// Each run writes only its own directory, so the results are the files a single process with
// --runs K writes, whoever ran them.

#include <memory>
#include <optional>

#include "evovox/cluster/job.h"

namespace evovox::cluster {

class RunQueue {
 public:
  // Collective: every rank constructs the queue with the same count.
  RunQueue(const Job& job, int count);
  // Collective: waits for every rank's runs (and, on rank 0, for the hand-out to end).
  ~RunQueue();
  RunQueue(const RunQueue&) = delete;
  RunQueue& operator=(const RunQueue&) = delete;

  // The next run index for this process, or nothing when all are taken.
  std::optional<int> next();
  // How many runs this process took.
  int taken() const { return taken_; }

 private:
  struct Distributed;
  const Job& job_;
  int count_;
  int taken_ = 0;
  int local_next_ = 0;  // one process: the next index
  std::unique_ptr<Distributed> distributed_;
};

}  // namespace evovox::cluster
