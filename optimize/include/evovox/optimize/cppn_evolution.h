#pragma once
// CPPN-NEAT on any Task: decode each genome over the design grid, evaluate the phenotypes in
// parallel (cached), feed the fitness back to NEAT, keep the best individual ever seen, and
// checkpoint everything needed to continue exactly where it stopped.

#include <cstdint>
#include <string>
#include <vector>

#include "evovox/cppn/decoder.h"
#include "evovox/cppn/genome.h"
#include "evovox/cppn/inputs.h"
#include "evovox/optimize/evaluation_pool.h"
#include "evovox/optimize/evolution.h"
#include "evovox/optimize/neat.h"

namespace evovox::optimize {

class CppnEvolution : public Evolution {
 public:
  CppnEvolution(const NeatOptions& neat, std::vector<cppn::CppnInput> inputs, cppn::DecoderSpec decoder, GridSize grid,
                double voxel_size_m, const Task& task, int threads, std::uint64_t seed);

  const GenerationStats& step() override;
  int generation() const override { return engine_.generation(); }
  int threads() const override { return pool_.threads(); }
  std::string best_genome_dot() const override;
  nlohmann::json checkpoint() const override;
  void restore(const nlohmann::json& doc, const std::string& origin) override;

  const NeatEngine& engine() const { return engine_; }
  VoxelLayout decode(const cppn::Genome& genome) const;

 private:
  NeatOptions options_;
  std::vector<cppn::CppnInput> inputs_;
  cppn::DecoderSpec decoder_;
  GridSize grid_;
  double voxel_size_m_;
  Eigen::ArrayXXd input_table_;
  EvaluationPool pool_;
  NeatEngine engine_;
};

}  // namespace evovox::optimize
