#pragma once
// Evaluates many phenotypes over a pool of threads, one TaskEvaluator per thread, with a cache
// keyed by the layout so that identical phenotypes (elites, neutral mutations) are solved once.
// Results depend only on the phenotypes, never on the thread count or scheduling.

#include <functional>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "evovox/optimize/task.h"

namespace evovox::optimize {

class EvaluationPool {
 public:
  // threads = 0 uses every hardware thread. cache_capacity bounds the cache (entries); the
  // cache is cleared when full, which keeps memory bounded without changing any result.
  EvaluationPool(const Task& task, int threads = 0, std::size_t cache_capacity = 200000);
  ~EvaluationPool();
  EvaluationPool(const EvaluationPool&) = delete;
  EvaluationPool& operator=(const EvaluationPool&) = delete;

  std::vector<Evaluation> evaluate(const std::vector<VoxelLayout>& phenotypes);

  // Runs body(0) .. body(count - 1) on the pool's threads (the caller's among them), each index
  // once, in no particular order; for independent work such as decoding genomes.
  void parallel_for(std::size_t count, const std::function<void(std::size_t index, int thread)>& body) const;

  int threads() const { return static_cast<int>(evaluators_.size()); }
  long cache_hits() const { return cache_hits_; }
  long evaluations() const { return evaluations_; }

 private:
  static std::string key_of(const VoxelLayout& layout);
  std::vector<std::unique_ptr<TaskEvaluator>> evaluators_;
  std::unordered_map<std::string, Evaluation> cache_;
  std::size_t cache_capacity_;
  long cache_hits_ = 0;
  long evaluations_ = 0;
};

}  // namespace evovox::optimize
