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

void EvaluationPool::parallel_for(std::size_t count, const std::function<void(std::size_t, int)>& body) const {
  std::atomic<std::size_t> next{0};
  auto run = [&](int thread) {
    for (std::size_t i = next.fetch_add(1); i < count; i = next.fetch_add(1)) body(i, thread);
  };
  const std::size_t helpers = std::min(evaluators_.size(), count);
  std::vector<std::thread> threads;
  for (std::size_t t = 1; t < helpers; ++t) threads.emplace_back(run, static_cast<int>(t));
  if (count > 0) run(0);
  for (auto& th : threads) th.join();
}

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
  parallel_for(work.size(), [&](std::size_t w, int thread) {
    results[work[w]] = evaluators_[static_cast<std::size_t>(thread)]->evaluate(phenotypes[work[w]]);
  });
  evaluations_ += static_cast<long>(work.size());

  for (std::size_t i = 0; i < phenotypes.size(); ++i) {
    if (source[i] >= 0) results[i] = results[static_cast<std::size_t>(source[i])];
  }
  if (cache_.size() + work.size() > cache_capacity_) cache_.clear();
  for (std::size_t w : work) cache_.emplace(keys[w], results[w]);
  return results;
}

}  // namespace evovox::optimize
