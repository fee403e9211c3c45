#pragma once
// Messages between rank 0 and the other ranks of a job for work shared within one run: rank 0
// sends a request (bytes) to a worker rank and later collects its reply; a worker receives
// requests one at a time and answers each. Without MPI (or in a job of one) there are no workers.
// All of a channel's MPI calls on rank 0 must come from one thread at a time.

#include <string>

#include "evovox/cluster/job.h"

namespace evovox::cluster {

class WorkerChannel {
 public:
  explicit WorkerChannel(const Job& job) : job_(job) {}
  // Ranks 1 .. size - 1.
  int workers() const { return job_.size() - 1; }

  // Rank 0: send `request` to worker rank `worker` (1-based rank).
  void send(int worker, const std::string& request) const;
  // Rank 0: a reply if one has arrived (from `*worker`); false otherwise, without waiting.
  bool poll(int* worker, std::string* reply) const;
  // Rank 0: tells every worker to stop serving.
  void stop_workers() const;

  // A worker: the next request, waiting for it (polling 0.1 ms apart, so an idle worker takes
  // almost no core); false when rank 0 said stop.
  bool receive(std::string* request) const;
  // A worker: what has arrived, without waiting (a worker with several threads keeps replying
  // while it listens).
  enum class Arrival { kNothing, kRequest, kStop };
  Arrival try_receive(std::string* request) const;
  void reply(const std::string& bytes) const;

 private:
  const Job& job_;
};

}  // namespace evovox::cluster
