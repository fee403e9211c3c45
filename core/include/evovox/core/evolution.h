#pragma once
// What every evolution run offers its driver (the CLI): one generation at a time, the history,
// the best individual ever seen, and exact checkpoints. CppnEvolution (CPPN-NEAT) and
// DirectEvolution (one gene per voxel) implement it on any Task.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/materials/voxel_layout.h"
#include "evovox/core/task.h"

namespace evovox::core {

// Upper limits of a run, checked when settings or checkpoints are read: a million generations
// of the seed's population is years of CPU on this solver, so larger values are typing errors.
inline constexpr int kMaxGenerations = 1'000'000;
inline constexpr int kMaxPopulation = 100'000;

// Whether generations and population lie in 1..kMaxGenerations and 2..kMaxPopulation; else
// `error` names the one outside and its range.
bool run_size_is_valid(int generations, int population, std::string* error);

struct GenerationStats {
  int generation = 0;
  double best_fitness = 0.0;    // of this generation
  double median_fitness = 0.0;  // of this generation
  int species = 0;              // NEAT species after this generation (1 for the direct encoding)
  // This generation's best valid individual (empty when none was valid): what a run reports
  // as "the resulting structure" at its end, the seed's measure for its control treatment
  // (7.3.5), where nothing keeps the best-ever individual alive.
  std::vector<double> best_objectives;
  std::vector<double> best_measurements;
  double best_ever_fitness = 0.0;
  std::vector<double> best_ever_objectives;
  long evaluations = 0;  // distinct phenotypes solved so far
  long cache_hits = 0;
};

struct BestIndividual {
  nlohmann::json genome;  // the encoding's own JSON form
  VoxelLayout phenotype;
  Evaluation evaluation;
  int generation = -1;
};

class Evolution {
 public:
  virtual ~Evolution() = default;
  // Evaluates the current generation, records its statistics, then breeds the next one.
  virtual const GenerationStats& step() = 0;
  virtual int generation() const = 0;
  const std::vector<GenerationStats>& history() const { return history_; }
  const std::optional<BestIndividual>& best() const { return best_; }
  // The best valid individual of the generation evaluated last in this session (not kept in
  // checkpoints): the run's "resulting structure" in the seed's sense (7.3.5).
  const std::optional<BestIndividual>& generation_best() const { return generation_best_; }
  // A Graphviz picture of the best genome, where the encoding has one (CPPNs).
  virtual std::string best_genome_dot() const { return {}; }

  virtual nlohmann::json checkpoint() const = 0;
  // Replaces the state with a checkpoint's; throws InputError (naming `origin`) when corrupt.
  virtual void restore(const nlohmann::json& doc, const std::string& origin) = 0;
  // After restore(): throws InputError (naming `origin` and the field) unless every recorded
  // evaluation has the task's objectives and measurements (a checkpoint of a run with another
  // number of modes, say, whose config.json was edited).
  void check_restored_against(const TaskDescription& task, const std::string& origin) const;

 protected:
  // Keeps the best valid individual seen so far and this generation's best. `genome_json(k)`
  // gives individual k's genome, asked for only when it is needed.
  template <typename GenomeJson>
  void update_best(int generation, const std::vector<VoxelLayout>& phenotypes,
                   const std::vector<Evaluation>& evaluations, GenomeJson&& genome_json) {
    std::optional<std::size_t> generation_best;
    for (std::size_t k = 0; k < evaluations.size(); ++k) {
      if (!evaluations[k].valid) continue;
      if (!generation_best || evaluations[k].fitness > evaluations[*generation_best].fitness) generation_best = k;
      if (!best_ || evaluations[k].fitness > best_->evaluation.fitness) {
        best_ = BestIndividual{genome_json(k), phenotypes[k], evaluations[k], generation};
      }
    }
    generation_best_.reset();
    if (generation_best) {
      const std::size_t k = *generation_best;
      generation_best_ = BestIndividual{genome_json(k), phenotypes[k], evaluations[k], generation};
    }
  }
  // Appends this generation's statistics (call after update_best). An invalid individual
  // counts with fitness 0. `solves` and `hits` are the evaluator's counts; the history's are
  // the run's, continued across resumed sessions.
  void append_stats(int generation, const std::vector<Evaluation>& evaluations, int species, long solves, long hits);
  // History and best individual as stored in checkpoints (the phenotype is rebuilt by the caller).
  nlohmann::json history_and_best_json() const;
  // `generations` is the number of generations the restored engine has evaluated: the history
  // must hold exactly those (0, 1, ..., generations - 1) and the best individual one of them.
  // The best genome itself is checked by the caller, which decodes it.
  // `solves` and `hits`: the evaluator's counts now, which the restored counts continue from.
  // (The evaluator's cache is not checkpointed: a resumed run may evaluate again a phenotype
  // it met before the interruption, so its counts can exceed an uninterrupted run's.)
  void restore_history_and_best(const nlohmann::json& doc, int generations, const std::string& origin, long solves,
                                long hits);

  std::vector<GenerationStats> history_;
  std::optional<BestIndividual> best_;
  std::optional<BestIndividual> generation_best_;
  // What the run's counts were beyond the evaluator's (from sessions before a resume).
  long solves_offset_ = 0;
  long hits_offset_ = 0;
};

}  // namespace evovox::core
