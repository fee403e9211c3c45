#pragma once
// One run's work shared among the ranks of an MPI job (`--distribute evaluations`): rank 0 keeps
// the engine and its evaluation pool, and the pool hands phenotypes, one at a time, to whichever
// worker slot is free (a worker rank has one per thread); a gradient run hands out its starts
// the same way. Each worker rank built the same task from the same settings and computes what
// it is sent until told to stop. The results are the ones one process computes: an evaluation
// depends on the phenotype only, a start on its index and design only.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "evovox/cluster/job.h"
#include "evovox/cluster/worker_channel.h"
#include "evovox/core/remote_workers.h"
#include "evovox/core/task.h"
#include "evovox/gradient/remote_starts.h"

namespace evovox::runs {

// Rank 0's view of the worker ranks, for core::EvaluationPool::set_remote_workers and
// gradient::GradientDesign::set_remote_starts (the two are used one after the other, never
// together). Each worker rank has as many slots as it has evaluation threads; it says how many
// when rank 0 asks, at construction.
class RankWorkers final : public core::RemoteWorkers, public gradient::RemoteStarts {
 public:
  // Collective with serve_evaluations on the workers: asks each its slots (waits for the answers).
  explicit RankWorkers(const cluster::Job& job);
  // Tells the workers to stop (they then leave serve_evaluations).
  ~RankWorkers() override;
  // Slots in all and free now (both kinds of work).
  int count() const override;
  int idle() const override;
  int ranks() const { return channel_.workers(); }
  void start(std::size_t index, const VoxelLayout& phenotype) override;
  bool poll(std::size_t* index, core::Evaluation* evaluation) override;
  void start(int start, const std::string& request) override;
  bool poll(int* start, std::string* reply) override;

  // What sharing cost: work sent (evaluations and starts; starts alone), the workers' time computing them, and the rest of
  // their round trips (messages, encoding, the polling latencies on both sides), in seconds.
  long sent() const { return sent_; }
  long starts_sent() const { return starts_sent_; }
  double evaluation_seconds() const { return evaluation_seconds_; }
  double overhead_seconds() const { return overhead_seconds_; }
  // The worker threads' idle share since construction: 1 - their work time / (slots x elapsed).
  double idle_fraction() const;

 private:
  struct InFlight {
    int worker = 0;  // rank
    std::chrono::steady_clock::time_point started;
  };
  void send(char kind, std::uint64_t tag, const std::string& payload);
  // The next reply of `kind`, if one has arrived: its tag and payload.
  bool receive(char kind, std::uint64_t* tag, std::string* payload);

  cluster::WorkerChannel channel_;
  std::chrono::steady_clock::time_point created_ = std::chrono::steady_clock::now();
  std::vector<int> slots_;  // per worker rank (index rank - 1)
  std::vector<int> busy_;
  std::map<std::pair<char, std::uint64_t>, InFlight> in_flight_;
  long sent_ = 0;
  long starts_sent_ = 0;
  double evaluation_seconds_ = 0.0;
  double overhead_seconds_ = 0.0;
};

// Work other than evaluations rank 0 may send (a gradient run's starts): request bytes in,
// reply bytes out; called from several threads at once.
using StartServer = std::function<std::string(const std::string& request)>;

// A worker rank's loop: evaluates the phenotypes rank 0 sends with `threads` evaluators of
// `task` (0: one per core) and, given `starts`, runs the gradient starts it sends, until told to
// stop. An error in the work is sent back to rank 0, which throws it.
void serve_evaluations(const core::Task& task, const cluster::Job& job, int threads = 1, const StartServer& starts = {});

// The wire format (exposed for tests): a layout and an evaluation as bytes and back.
std::string encode_layout(const VoxelLayout& layout);
VoxelLayout decode_layout(const std::string& bytes);
std::string encode_evaluation(const core::Evaluation& evaluation);
core::Evaluation decode_evaluation(const std::string& bytes);

}  // namespace evovox::runs
