#pragma once
// CPPN-NEAT on any Task: decode each genome over the design grid, evaluate the phenotypes in
// parallel (cached), feed the fitness back to NEAT, keep the best individual ever seen, and
// checkpoint everything needed to continue exactly where it stopped.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/cppn/decoder.h"
#include "evovox/cppn/genome.h"
#include "evovox/cppn/inputs.h"
#include "evovox/optimize/evaluation_pool.h"
#include "evovox/optimize/neat.h"
#include "evovox/optimize/task.h"

namespace evovox::optimize {

struct GenerationStats {
  int generation = 0;
  double best_fitness = 0.0;    // of this generation
  double median_fitness = 0.0;  // of this generation
  int species = 0;
  double best_ever_fitness = 0.0;
  std::vector<double> best_ever_objectives;
  long evaluations = 0;  // distinct phenotypes solved so far
  long cache_hits = 0;
};

struct BestIndividual {
  cppn::Genome genome;
  VoxelLayout phenotype;
  Evaluation evaluation;
  int generation = -1;
};

class CppnEvolution {
 public:
  CppnEvolution(const NeatOptions& neat, std::vector<cppn::CppnInput> inputs, cppn::DecoderSpec decoder, GridSize grid,
                double voxel_size_m, const Task& task, int threads, std::uint64_t seed);

  // Evaluates the current generation, records its statistics, then breeds the next one.
  const GenerationStats& step();
  int generation() const { return engine_.generation(); }
  const std::vector<GenerationStats>& history() const { return history_; }
  const std::optional<BestIndividual>& best() const { return best_; }
  const NeatEngine& engine() const { return engine_; }
  VoxelLayout decode(const cppn::Genome& genome) const;
  int threads() const { return pool_.threads(); }

  nlohmann::json checkpoint() const;
  // Replaces the state with a checkpoint's; throws InputError (naming `origin`) when corrupt.
  void restore(const nlohmann::json& doc, const std::string& origin);

 private:
  NeatOptions options_;
  std::vector<cppn::CppnInput> inputs_;
  cppn::DecoderSpec decoder_;
  GridSize grid_;
  double voxel_size_m_;
  Eigen::ArrayXXd input_table_;
  EvaluationPool pool_;
  NeatEngine engine_;
  std::vector<GenerationStats> history_;
  std::optional<BestIndividual> best_;
};

}  // namespace evovox::optimize
