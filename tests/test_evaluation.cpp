// The core's evaluation seam: the threaded, cached pool gives what a plain loop over the task's
// evaluator gives, whatever its thread count, answers repeated phenotypes from its cache, and
// keeps its threads across batches. Named quantities and the run files built from them.

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <string>
#include <set>
#include <thread>

#include "evovox/core/evaluation_pool.h"
#include "evovox/core/parallel_for.h"
#include "evovox/core/run_files.h"
#include "support/layouts.h"

namespace evovox::core {
namespace {

// A task cheap enough to run thousands of times: the fitness is the share of stiff voxels, and
// each evaluator records which thread used it.
class CountingTask : public Task {
 public:
  CountingTask() {
    description_.name = "counting";
    description_.objectives = {{"stiff_fraction", "stiff fraction", "1", Goal::kMaximize, "", 0}};
    description_.measurements = {{"voxels", "voxels", "1", Goal::kReport, "", 0}};
  }
  const TaskDescription& description() const override { return description_; }
  std::unique_ptr<TaskEvaluator> make_evaluator() const override {
    ++evaluators_made;
    return std::make_unique<Evaluator>(*this);
  }
  mutable std::atomic<int> evaluators_made{0};
  mutable std::atomic<long> evaluations{0};
  mutable std::mutex mutex;
  mutable std::set<std::thread::id> threads_seen;

 private:
  struct Evaluator : TaskEvaluator {
    explicit Evaluator(const CountingTask& task) : task(task) {}
    Evaluation evaluate(const VoxelLayout& phenotype) override {
      ++task.evaluations;
      {
        std::lock_guard lock(task.mutex);
        task.threads_seen.insert(std::this_thread::get_id());
      }
      Evaluation e;
      double stiff = 0.0;
      for (MaterialIndex m : phenotype.materials()) stiff += m == 2 ? 1.0 : 0.0;
      const double voxels = static_cast<double>(phenotype.materials().size());
      e.objectives = {stiff / voxels};
      e.measurements = {voxels};
      e.fitness = stiff / voxels;
      e.valid = true;
      e.status = "ok";
      return e;
    }
    const CountingTask& task;
  };
  TaskDescription description_;
};

std::vector<VoxelLayout> batch(unsigned first_seed, int count) {
  std::vector<VoxelLayout> layouts;
  for (int k = 0; k < count; ++k) layouts.push_back(test::random_layout({5, 4, 1}, first_seed + static_cast<unsigned>(k)));
  return layouts;
}

class PoolThreads : public ::testing::TestWithParam<int> {};

TEST_P(PoolThreads, GivesWhatAPlainLoopGivesAndSolvesEachPhenotypeOnce) {
  const CountingTask task;
  EvaluationPool pool(task, GetParam());
  EXPECT_EQ(pool.workers(), GetParam());
  EXPECT_EQ(task.evaluators_made, GetParam());
  auto reference = task.make_evaluator();
  std::vector<VoxelLayout> layouts = batch(1, 40);
  layouts.push_back(layouts[3]);  // a duplicate inside the batch
  const std::vector<Evaluation> results = pool.evaluate(layouts);
  ASSERT_EQ(results.size(), layouts.size());
  for (std::size_t k = 0; k < layouts.size(); ++k) {
    EXPECT_EQ(results[k].fitness, reference->evaluate(layouts[k]).fitness) << k;
  }
  EXPECT_EQ(pool.evaluations(), 40);
  EXPECT_EQ(pool.cache_hits(), 1);
  // The next batch repeats ten of them: answered from the cache.
  std::vector<VoxelLayout> again = batch(31, 20);
  const long before = task.evaluations;
  pool.evaluate(again);
  EXPECT_EQ(task.evaluations - before, 10);
  EXPECT_EQ(pool.cache_hits(), 11);
}

TEST_P(PoolThreads, KeepsItsThreadsAcrossBatchesAndCoversEveryIndexOnce) {
  const CountingTask task;
  EvaluationPool pool(task, GetParam());
  // Many small jobs in a row: each index exactly once, no job lost between them.
  for (std::size_t count : {0u, 1u, 2u, 3u, 7u, 64u, 1000u}) {
    for (int repeat = 0; repeat < 20; ++repeat) {
      std::vector<std::atomic<int>> hits(count);
      pool.parallel_for(count, [&](std::size_t i) { ++hits[i]; });
      for (std::size_t i = 0; i < count; ++i) ASSERT_EQ(hits[i].load(), 1) << count << " " << i;
    }
  }
  for (unsigned b = 0; b < 30; ++b) pool.evaluate(batch(1000 + 50 * b, 50));
  // Thread identities: the caller and at most workers - 1 helpers, made once.
  EXPECT_LE(task.threads_seen.size(), static_cast<std::size_t>(GetParam()));
  EXPECT_EQ(task.evaluators_made, GetParam());
}

INSTANTIATE_TEST_SUITE_P(Counts, PoolThreads, ::testing::Values(1, 2, 3, 4, 8));

TEST(BatchEvaluator, DefaultParallelForRunsEveryIndexOnTheCaller) {
  struct Serial : BatchEvaluator {
    std::vector<Evaluation> evaluate(const std::vector<VoxelLayout>& p) override { return std::vector<Evaluation>(p.size()); }
    long evaluations() const override { return 0; }
  } serial;
  std::vector<int> order;
  serial.parallel_for(5, [&](std::size_t i) { order.push_back(static_cast<int>(i)); });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(serial.workers(), 1);
}

// core::parallel_for: every item once, on up to the threads asked for, and the first failing
// item's error (by index) reaches the caller after every thread has stopped.
TEST(ParallelFor, RunsEveryItemOnceAndRethrowsTheLowestFailure) {
  for (const int threads : {0, 1, 2, 5}) {
    std::vector<int> hits(37, 0);
    std::mutex mutex;
    std::set<std::thread::id> ids;
    evovox::core::parallel_for(hits.size(), threads, [&](std::size_t k) {
      ++hits[k];
      const std::lock_guard lock(mutex);
      ids.insert(std::this_thread::get_id());
    });
    EXPECT_EQ(hits, std::vector<int>(37, 1)) << threads;
    if (threads > 0) {
      EXPECT_LE(ids.size(), static_cast<std::size_t>(threads));
    }
  }
  evovox::core::parallel_for(0, 2, [](std::size_t) { FAIL() << "no items, no calls"; });
  try {
    evovox::core::parallel_for(8, 1, [](std::size_t k) {
      if (k >= 3) throw std::runtime_error("item " + std::to_string(k));
    });
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "item 3");  // one thread: item 3 fails first and the rest are skipped
  }
  EXPECT_THROW(evovox::core::parallel_for(6, 2, [](std::size_t k) {
                 if (k == 5) throw std::invalid_argument("last");
               }),
               std::invalid_argument);
}

TEST(Quantities, NamedValuesAndTheirJson) {
  const std::vector<Quantity> q = {{"error_mode_1", "error", "1", Goal::kTowardZero, "mode", 1},
                                   {"error_mode_2", "error", "1", Goal::kTowardZero, "mode", 2}};
  EXPECT_EQ(named_values(q, {0.5, -0.25}), (nlohmann::json{{"error_mode_1", 0.5}, {"error_mode_2", -0.25}}));
  const nlohmann::json doc = q;
  EXPECT_EQ(doc[0]["goal"], "toward_zero");
  EXPECT_EQ(doc.get<std::vector<Quantity>>(), q);
}

TEST(RunFiles, GenerationsCsvNamesEveryObjective) {
  TaskDescription d;
  d.objectives = {{"a", "a", "1", Goal::kMaximize, "", 0}, {"b", "b", "Hz", Goal::kMinimize, "", 0}};
  GenerationStats with{3, 2.0, 1.0, 4, {0.5, 7.0}, {}, 2.5, {0.25, 6.0}, 99, 5};
  GenerationStats without{4, 0.0, 0.0, 1, {}, {}, 2.5, {0.25, 6.0}, 120, 9};
  EXPECT_EQ(generations_csv(d, {with, without}),
            "generation,best_fitness,median_fitness,species,best_ever_fitness,evaluations,cache_hits,best_a,best_b,"
            "generation_best_a,generation_best_b\n"
            "3,2,1,4,2.5,99,5,0.25,6,0.5,7\n"
            "4,0,0,1,2.5,120,9,0.25,6,,\n");
}

}  // namespace
}  // namespace evovox::core
