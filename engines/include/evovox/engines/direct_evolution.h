#pragma once
// The direct encoding baseline (Cheney 2017, chapter 2, after GAlib): one gene per voxel and
// decoder output, a generational genetic algorithm with tournament selection, uniform
// crossover, Gaussian mutation and elitism. Same decoders, tasks and run files as CPPN-NEAT.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "evovox/cppn/decoder.h"
#include "evovox/core/batch_evaluator.h"
#include "evovox/core/evolution.h"
#include "evovox/engines/neat.h"

namespace evovox::engines {

struct DirectOptions {
  int population_size = 30;
  // Each gene (a value in [-1, 1]) mutates with this probability by a Gaussian step of
  // mutation_sigma, then is clamped to [-1, 1]; 0 means 1 / number of genes, the usual GA rate
  // of one mutated gene per offspring on average.
  double mutation_rate = 0.0;
  double mutation_sigma = 0.5;
  // Offspring made by uniform crossover of two parents (the rest copy one parent).
  double crossover_probability = 0.5;
  int tournament_size = 2;
  // Best individuals copied unchanged into the next generation (fitness selection only).
  int elites = 1;
  SelectionMode selection = SelectionMode::kFitness;

  bool IsValid(std::string* error) const;
};

class DirectEvolution : public core::Evolution {
 public:
  DirectEvolution(const DirectOptions& options, cppn::DecoderSpec decoder, GridSize grid, double voxel_size_m,
                  core::BatchEvaluator& evaluator, std::uint64_t seed);

  const core::GenerationStats& step() override;
  int generation() const override { return generation_; }
  nlohmann::json checkpoint() const override;
  void restore(const nlohmann::json& doc, const std::string& origin) override;

  VoxelLayout decode(const std::vector<double>& genes) const;
  const std::vector<std::vector<double>>& population() const { return population_; }

 private:
  double uniform(double lo, double hi);
  double gaussian();
  int pick(int n);
  int select(const std::vector<double>& fitness);
  nlohmann::json genes_json(const std::vector<double>& genes) const;

  DirectOptions options_;
  cppn::DecoderSpec decoder_;
  GridSize grid_;
  double voxel_size_m_;
  int outputs_;
  core::BatchEvaluator& evaluator_;
  std::mt19937_64 rng_;
  std::vector<std::vector<double>> population_;
  int generation_ = 0;
};

}  // namespace evovox::engines
