#include "evovox/optimize/evaluation_pool.h"

#include <atomic>
#include <thread>

namespace evovox::optimize {

EvaluationPool::EvaluationPool(const Task& task, int threads, std::size_t cache_capacity)
    : cache_capacity_(cache_capacity) {
  int count = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  if (count < 1) count = 1;
  for (int t = 0; t < count; ++t) evaluators_.push_back(task.make_evaluator());
}

EvaluationPool::~EvaluationPool() = default;

std::string EvaluationPool::key_of(const VoxelLayout& layout) {
  const auto& s = layout.size();
  std::string key(reinterpret_cast<const char*>(&s), sizeof s);
  key.append(reinterpret_cast<const char*>(layout.materials().data()), layout.materials().size());
  return key;
}

std::vector<Evaluation> EvaluationPool::evaluate(const std::vector<VoxelLayout>& phenotypes) {
  std::vector<Evaluation> results(phenotypes.size());
  std::vector<std::string> keys(phenotypes.size());
  std::vector<long> source(phenotypes.size(), -1);  // index of the batch entry solving it
  // Cached phenotypes are answered at once; duplicates within the batch are solved once.
  std::vector<std::size_t> work;
  std::unordered_map<std::string, std::size_t> first_of;
  for (std::size_t i = 0; i < phenotypes.size(); ++i) {
    keys[i] = key_of(phenotypes[i]);
    if (auto hit = cache_.find(keys[i]); hit != cache_.end()) {
      results[i] = hit->second;
      ++cache_hits_;
    } else if (auto first = first_of.find(keys[i]); first != first_of.end()) {
      source[i] = static_cast<long>(first->second);
      ++cache_hits_;
    } else {
      first_of.emplace(keys[i], i);
      work.push_back(i);
    }
  }
  std::atomic<std::size_t> next{0};
  auto run = [&](TaskEvaluator* evaluator) {
    for (std::size_t w = next.fetch_add(1); w < work.size(); w = next.fetch_add(1)) {
      results[work[w]] = evaluator->evaluate(phenotypes[work[w]]);
    }
  };
  const std::size_t helpers = std::min(evaluators_.size(), work.size());
  std::vector<std::thread> threads;
  for (std::size_t t = 1; t < helpers; ++t) threads.emplace_back(run, evaluators_[t].get());
  if (!work.empty()) run(evaluators_[0].get());
  for (auto& th : threads) th.join();
  evaluations_ += static_cast<long>(work.size());

  for (std::size_t i = 0; i < phenotypes.size(); ++i) {
    if (source[i] >= 0) results[i] = results[static_cast<std::size_t>(source[i])];
  }
  if (cache_.size() + work.size() > cache_capacity_) cache_.clear();
  for (std::size_t w : work) cache_.emplace(keys[w], results[w]);
  return results;
}

}  // namespace evovox::optimize
