#pragma once
// The in-process batch evaluator: a fixed set of threads that live as long as the pool, one
// TaskEvaluator per thread, and a cache keyed by the layout so that identical phenotypes (elites,
// neutral mutations) are evaluated once. Results depend only on the phenotypes, never on the
// thread count or scheduling.

#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "evovox/core/batch_evaluator.h"
#include "evovox/core/remote_workers.h"

namespace evovox::core {

class EvaluationPool final : public BatchEvaluator {
 public:
  // threads = 0 uses every hardware thread. cache_capacity bounds the cache (entries); the
  // cache is cleared when full, which keeps memory bounded without changing any result.
  explicit EvaluationPool(const Task& task, int threads = 0, std::size_t cache_capacity = 200000);
  ~EvaluationPool() override;
  EvaluationPool(const EvaluationPool&) = delete;
  EvaluationPool& operator=(const EvaluationPool&) = delete;

  std::vector<Evaluation> evaluate(const std::vector<VoxelLayout>& phenotypes) override;
  // Evaluations shared with workers in other processes from now on (nullptr: this process
  // only). The pool does not own them; they must outlive it or be unset.
  void set_remote_workers(RemoteWorkers* remote) { remote_ = remote; }
  void parallel_for(std::size_t count, const std::function<void(std::size_t index)>& body) override;
  int workers() const override { return static_cast<int>(evaluators_.size()); }
  long evaluations() const override { return evaluations_; }
  long cache_hits() const override { return cache_hits_; }

 private:
  // body(index, thread) for every index; thread k uses evaluators_[k]. The caller is thread 0.
  void run_on_threads(std::size_t count, const std::function<void(std::size_t index, int thread)>& body);
  void worker_loop(int thread);
  // run_on_threads with the remote workers taking indices from the same queue too: a thread of
  // this process feeds them and stores what `store` receives.
  void run_with_remote(std::size_t count, const std::function<void(std::size_t, int)>& body,
                       const std::function<const VoxelLayout&(std::size_t)>& phenotype,
                       const std::function<void(std::size_t, Evaluation&&)>& store);
  static std::string key_of(const VoxelLayout& layout);
  // The two halves every job shares (with mutex_ held through `lock`): publish `body` over
  // indices 0 .. count - 1 to the helpers; then take indices on this thread until none are left
  // and wait until every helper has left the job.
  void start_job(std::size_t count, const std::function<void(std::size_t, int)>& body);
  void work_and_wait(std::unique_lock<std::mutex>& lock, const std::function<void(std::size_t, int)>& body);

  const Task& task_;
  std::vector<std::unique_ptr<TaskEvaluator>> evaluators_;
  std::unordered_map<std::string, Evaluation> cache_;
  std::size_t cache_capacity_;
  long cache_hits_ = 0;
  long evaluations_ = 0;

  // The job the helper threads share: indices are taken from next_ until count_.
  std::vector<std::thread> helpers_;
  std::mutex mutex_;
  std::condition_variable job_ready_, job_done_;
  const std::function<void(std::size_t, int)>* job_ = nullptr;
  std::size_t count_ = 0;
  std::size_t next_ = 0;
  long job_serial_ = 0;   // bumped for every job, so a helper takes each job once
  int busy_helpers_ = 0;  // helpers still working on the current job
  bool stopping_ = false;
  RemoteWorkers* remote_ = nullptr;
};

}  // namespace evovox::core
