#include "evovox/core/evaluation_pool.h"

#include <algorithm>
#include <chrono>

#include "evovox/core/poll_pause.h"

namespace evovox::core {

EvaluationPool::EvaluationPool(const Task& task, int threads, std::size_t cache_capacity)
    : task_(task), cache_capacity_(cache_capacity) {
  int count = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  if (count < 1) count = 1;
  for (int t = 0; t < count; ++t) evaluators_.push_back(task.make_evaluator());
  for (int t = 1; t < count; ++t) helpers_.emplace_back(&EvaluationPool::worker_loop, this, t);
}

EvaluationPool::~EvaluationPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  job_ready_.notify_all();
  for (std::thread& helper : helpers_) helper.join();
}

void EvaluationPool::worker_loop(int thread) {
  long seen = 0;
  std::unique_lock lock(mutex_);
  for (;;) {
    job_ready_.wait(lock, [&] { return stopping_ || job_serial_ != seen; });
    if (stopping_) return;
    seen = job_serial_;
    const auto& body = *job_;
    while (next_ < count_) {
      const std::size_t index = next_++;
      lock.unlock();
      body(index, thread);
      lock.lock();
    }
    if (--busy_helpers_ == 0) job_done_.notify_one();
  }
}

void EvaluationPool::run_on_threads(std::size_t count, const std::function<void(std::size_t, int)>& body) {
  if (count == 0) return;
  if (helpers_.empty() || count == 1) {
    for (std::size_t i = 0; i < count; ++i) body(i, 0);
    return;
  }
  std::unique_lock lock(mutex_);
  start_job(count, body);
  work_and_wait(lock, body);
  job_ = nullptr;
}

void EvaluationPool::start_job(std::size_t count, const std::function<void(std::size_t, int)>& body) {
  job_ = &body;
  count_ = count;
  next_ = 0;
  busy_helpers_ = static_cast<int>(helpers_.size());
  ++job_serial_;
  job_ready_.notify_all();
}

void EvaluationPool::work_and_wait(std::unique_lock<std::mutex>& lock, const std::function<void(std::size_t, int)>& body) {
  while (next_ < count_) {
    const std::size_t index = next_++;
    lock.unlock();
    body(index, 0);
    lock.lock();
  }
  // Every helper must have left the job before `body` goes out of scope.
  job_done_.wait(lock, [&] { return busy_helpers_ == 0; });
}

void EvaluationPool::run_with_remote(std::size_t count, const std::function<void(std::size_t, int)>& body,
                                     const std::function<const VoxelLayout&(std::size_t)>& phenotype,
                                     const std::function<void(std::size_t, Evaluation&&)>& store) {
  std::unique_lock lock(mutex_);
  start_job(count, body);
  // The feeder: hands queued indices to idle remote workers and stores their results, polling
  // with a PollPause so that it takes almost nothing from the local threads.
  std::thread feeder([&]() {
    int outstanding = 0;
    PollPause pause;
    std::unique_lock feed_lock(mutex_);
    for (;;) {
      while (remote_->idle() > 0 && next_ < count_) {
        const std::size_t index = next_++;
        feed_lock.unlock();
        remote_->start(index, phenotype(index));
        ++outstanding;
        feed_lock.lock();
      }
      const bool queue_empty = next_ >= count_;
      feed_lock.unlock();
      std::size_t index = 0;
      Evaluation evaluation;
      bool any = false;
      while (remote_->poll(&index, &evaluation)) {
        store(index, std::move(evaluation));
        --outstanding;
        any = true;
      }
      if (queue_empty && outstanding == 0) return;
      pause.after(any);
      feed_lock.lock();
    }
  });
  work_and_wait(lock, body);
  lock.unlock();
  feeder.join();
  lock.lock();
  job_ = nullptr;
}

void EvaluationPool::parallel_for(std::size_t count, const std::function<void(std::size_t)>& body) {
  run_on_threads(count, [&](std::size_t index, int) { body(index); });
}

std::string EvaluationPool::key_of(const VoxelLayout& layout) {
  const auto& s = layout.size();
  std::string key(reinterpret_cast<const char*>(&s), sizeof s);
  key.append(reinterpret_cast<const char*>(layout.materials().data()), layout.materials().size());
  // A robot's controller is part of what is evaluated: the same body with other phases is
  // another phenotype.
  if (const auto& control = layout.control()) {
    key.push_back('c');
    key.append(reinterpret_cast<const char*>(&control->frequency_hz), sizeof(double));
    key.append(reinterpret_cast<const char*>(control->phase_offsets_rad.data()),
               control->phase_offsets_rad.size() * sizeof(double));
  }
  if (const auto& closed = layout.closed_loop()) {
    key.push_back('n');
    for (double v : {closed->clock_frequency_hz, closed->strain_amplitude, closed->update_interval_s}) {
      key.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
    for (const SynapseWeights& w : closed->synapses) key.append(reinterpret_cast<const char*>(w.data()), w.size());
  }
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
  const auto local = [&](std::size_t w, int thread) {
    results[work[w]] = evaluators_[static_cast<std::size_t>(thread)]->evaluate(phenotypes[work[w]]);
  };
  if (remote_ != nullptr && remote_->count() > 0 && !work.empty()) {
    // Most expensive first (longest processing time first): the queue's tail is then made of
    // short evaluations, which even out the processes' finishing times.
    std::vector<double> cost(phenotypes.size(), 0.0);
    for (std::size_t w : work) cost[w] = task_.relative_cost(phenotypes[w]);
    std::stable_sort(work.begin(), work.end(), [&](std::size_t x, std::size_t y) { return cost[x] > cost[y]; });
    run_with_remote(
        work.size(), local, [&](std::size_t w) -> const VoxelLayout& { return phenotypes[work[w]]; },
        [&](std::size_t w, Evaluation&& e) { results[work[w]] = std::move(e); });
  } else {
    run_on_threads(work.size(), local);
  }
  evaluations_ += static_cast<long>(work.size());

  for (std::size_t i = 0; i < phenotypes.size(); ++i) {
    if (source[i] >= 0) results[i] = results[static_cast<std::size_t>(source[i])];
  }
  if (cache_.size() + work.size() > cache_capacity_) cache_.clear();
  for (std::size_t w : work) cache_.emplace(keys[w], results[w]);
  return results;
}

}  // namespace evovox::core
