#include "evovox/cluster/run_queue.h"

#include <cassert>
#include <chrono>
#include <mutex>
#include <thread>

#ifdef EVOVOX_WITH_MPI
#include <mpi.h>
#endif

namespace evovox::cluster {

// Rank 0's hand-out: a counter shared by its own main thread and the thread that answers the
// other ranks' requests (tag kAsk: an empty message; answer tag kRun: the index, or -1 when all
// are taken; every other rank is answered -1 exactly once, and then the thread ends).
struct RunQueue::Distributed {
  std::mutex mutex;
  int next = 0;
  std::thread server;

  int take(int count) {
    std::lock_guard<std::mutex> lock(mutex);
    return next < count ? next++ : -1;
  }
};

namespace {
constexpr int kAsk = 7101;
constexpr int kRun = 7102;
}  // namespace

RunQueue::RunQueue(const Job& job, int count) : job_(job), count_(count) {
  assert(count >= 0);
#ifdef EVOVOX_WITH_MPI
  if (job_.distributed()) {
    distributed_ = std::make_unique<Distributed>();
    if (job_.rank() == 0) {
      Distributed* d = distributed_.get();
      const int others = job_.size() - 1;
      const int runs = count_;
      d->server = std::thread([d, others, runs]() {
        int finished = 0;
        while (finished < others) {
          // A blocking receive would spin (Open MPI polls) on the core rank 0 computes on:
          // probe and sleep instead; a millisecond's delay is nothing against a run.
          MPI_Status status;
          int arrived = 0;
          MPI_Iprobe(MPI_ANY_SOURCE, kAsk, MPI_COMM_WORLD, &arrived, &status);
          if (!arrived) {
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
            continue;
          }
          MPI_Recv(nullptr, 0, MPI_INT, status.MPI_SOURCE, kAsk, MPI_COMM_WORLD, &status);
          const int index = d->take(runs);
          MPI_Send(&index, 1, MPI_INT, status.MPI_SOURCE, kRun, MPI_COMM_WORLD);
          if (index < 0) ++finished;
        }
      });
    }
  }
#endif
}

RunQueue::~RunQueue() {
#ifdef EVOVOX_WITH_MPI
  if (distributed_) {
    if (distributed_->server.joinable()) distributed_->server.join();
    job_.barrier();
  }
#endif
}

std::optional<int> RunQueue::next() {
#ifdef EVOVOX_WITH_MPI
  if (distributed_) {
    int index = -1;
    if (job_.rank() == 0) {
      index = distributed_->take(count_);
    } else {
      MPI_Send(nullptr, 0, MPI_INT, 0, kAsk, MPI_COMM_WORLD);
      MPI_Recv(&index, 1, MPI_INT, 0, kRun, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    }
    if (index < 0) return std::nullopt;
    ++taken_;
    return index;
  }
#endif
  if (local_next_ >= count_) return std::nullopt;
  ++taken_;
  return local_next_++;
}

}  // namespace evovox::cluster
