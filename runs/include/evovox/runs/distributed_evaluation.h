#pragma once
// One run's evaluations shared among the ranks of an MPI job (`--distribute evaluations`): rank
// 0 keeps the engine and its evaluation pool, and the pool hands phenotypes, one at a time, to
// whichever worker rank is idle; each worker rank built the same task from the same settings
// (or the run's config.json on resume) and evaluates what it is sent until told to stop. The
// results are the ones one process computes: evaluation depends on the phenotype only.

#include <chrono>
#include <string>
#include <vector>

#include "evovox/cluster/job.h"
#include "evovox/cluster/worker_channel.h"
#include "evovox/core/remote_workers.h"
#include "evovox/core/task.h"

namespace evovox::runs {

// Rank 0's view of the worker ranks, for core::EvaluationPool::set_remote_workers.
class RankWorkers final : public core::RemoteWorkers {
 public:
  explicit RankWorkers(const cluster::Job& job);
  // Tells the workers to stop (they then leave serve_evaluations).
  ~RankWorkers() override;
  int count() const override { return channel_.workers(); }
  int idle() const override;
  void start(std::size_t index, const VoxelLayout& phenotype) override;
  bool poll(std::size_t* index, core::Evaluation* evaluation) override;

  // What sharing cost: evaluations sent, the workers' time evaluating them, and the rest of
  // their round trips (messages, encoding, the polling latencies on both sides), in seconds.
  long sent() const { return sent_; }
  double evaluation_seconds() const { return evaluation_seconds_; }
  double overhead_seconds() const { return overhead_seconds_; }

 private:
  cluster::WorkerChannel channel_;
  std::vector<long> holding_;  // per worker rank (index rank - 1): the index it evaluates, or -1
  std::vector<std::chrono::steady_clock::time_point> started_;
  long sent_ = 0;
  double evaluation_seconds_ = 0.0;
  double overhead_seconds_ = 0.0;
};

// A worker rank's loop: evaluates the phenotypes rank 0 sends with one evaluator of `task`.
void serve_evaluations(const core::Task& task, const cluster::Job& job);

// The wire format (exposed for tests): a layout and an evaluation as bytes and back.
std::string encode_layout(const VoxelLayout& layout);
VoxelLayout decode_layout(const std::string& bytes);
std::string encode_evaluation(const core::Evaluation& evaluation);
core::Evaluation decode_evaluation(const std::string& bytes);

}  // namespace evovox::runs
