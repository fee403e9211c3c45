#pragma once
// CPPN-NEAT on any Task: decode each genome over the design grid, evaluate the phenotypes
// through a batch evaluator, feed the fitness back to NEAT, keep the best individual ever seen, and
// checkpoint everything needed to continue exactly where it stopped.

#include <cstdint>
#include <string>
#include <vector>

#include "evovox/cppn/decoder.h"
#include "evovox/cppn/genome.h"
#include "evovox/cppn/inputs.h"
#include "evovox/core/batch_evaluator.h"
#include "evovox/core/evolution.h"
#include "evovox/engines/neat.h"

namespace evovox::engines {

class CppnEvolution : public core::Evolution {
 public:
  CppnEvolution(const NeatOptions& neat, std::vector<cppn::CppnInput> inputs, cppn::DecoderSpec decoder, GridSize grid,
                double voxel_size_m, core::BatchEvaluator& evaluator, std::uint64_t seed);

  const core::GenerationStats& step() override;
  int generation() const override { return engine_.generation(); }
  std::string best_genome_dot() const override;
  nlohmann::json checkpoint() const override;
  void restore(const nlohmann::json& doc, const std::string& origin) override;

  const NeatEngine& engine() const { return engine_; }
  // SelectionMode::kPareto ranks on the task's objectives: their goals (from the task's
  // description; report-only ones are left out). Needed before the first step() in that mode.
  void set_objective_goals(std::vector<core::Goal> goals);
  // The same, from the task's description.
  void set_objectives_of(const core::TaskDescription& task);
  VoxelLayout decode(const cppn::Genome& genome) const;
  // The next generation starts from `genome` and its mutants (NeatEngine::seed_population).
  void seed_population(const cppn::Genome& genome) { engine_.seed_population(genome); }

 private:
  NeatOptions options_;
  std::vector<cppn::CppnInput> inputs_;
  cppn::DecoderSpec decoder_;
  GridSize grid_;
  double voxel_size_m_;
  Eigen::ArrayXXd input_table_;
  core::BatchEvaluator& evaluator_;
  NeatEngine engine_;
  std::vector<core::Goal> goals_;
  bool goals_set_ = false;
};

}  // namespace evovox::engines
