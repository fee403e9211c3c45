#include "evovox/engines/cppn_evolution.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "evovox/cppn/genome_io.h"
#include "evovox/cppn/network.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::engines {

CppnEvolution::CppnEvolution(const NeatOptions& neat, std::vector<cppn::CppnInput> inputs, cppn::DecoderSpec decoder,
                             GridSize grid, double voxel_size_m, core::BatchEvaluator& evaluator, std::uint64_t seed)
    : options_(neat),
      inputs_(std::move(inputs)),
      decoder_(std::move(decoder)),
      grid_(grid),
      voxel_size_m_(voxel_size_m),
      input_table_(cppn::input_table(grid, inputs_)),
      evaluator_(evaluator),
      engine_(neat, static_cast<int>(inputs_.size()), decoder_.outputs_needed(), seed) {
  decoder_.validate();
}

VoxelLayout CppnEvolution::decode(const cppn::Genome& genome) const {
  const cppn::CompiledNetwork network(genome);
  return cppn::decode(decoder_, network.evaluate(input_table_), grid_, voxel_size_m_);
}

const core::GenerationStats& CppnEvolution::step() {
  std::vector<Individual>& population = engine_.population();
  // Decoding is about 3 % of a generation's work: done on the pool's threads too.
  std::vector<VoxelLayout> phenotypes(population.size());
  evaluator_.parallel_for(population.size(), [&](std::size_t k) { phenotypes[k] = decode(population[k].genome); });
  const std::vector<core::Evaluation> evaluations = evaluator_.evaluate(phenotypes);
  const bool pareto = options_.selection == SelectionMode::kPareto;
  if (pareto && !goals_set_) throw std::logic_error("CppnEvolution: Pareto selection without the objectives' goals");
  for (std::size_t k = 0; k < population.size(); ++k) {
    population[k].fitness = evaluations[k].valid ? evaluations[k].fitness : 0.0;
    population[k].objectives.clear();
    if (!pareto) continue;
    // Larger is better for the engine; an invalid individual is worst on every objective.
    for (std::size_t j = 0; j < goals_.size(); ++j) {
      const double v = j < evaluations[k].objectives.size() ? evaluations[k].objectives[j] : 0.0;
      double better = 0.0;
      switch (goals_[j]) {
        case core::Goal::kMaximize: better = v; break;
        case core::Goal::kMinimize: better = -v; break;
        case core::Goal::kTowardZero: better = -std::abs(v); break;
        case core::Goal::kReport: continue;
      }
      population[k].objectives.push_back(evaluations[k].valid && std::isfinite(better) ? better
                                                                                      : -std::numeric_limits<double>::max());
    }
  }
  const int generation = engine_.generation();
  update_best(generation, phenotypes, evaluations, [&](std::size_t k) { return cppn::to_json(population[k].genome); });
  engine_.evolve();  // speciates the evaluated generation, then breeds the next
  append_stats(generation, evaluations, static_cast<int>(engine_.species().size()), evaluator_.evaluations(), evaluator_.cache_hits());
  return history_.back();
}

void CppnEvolution::set_objective_goals(std::vector<core::Goal> goals) {
  goals_ = std::move(goals);
  goals_set_ = true;
}

void CppnEvolution::set_objectives_of(const core::TaskDescription& task) {
  std::vector<core::Goal> goals;
  for (const core::Quantity& q : task.objectives) goals.push_back(q.goal);
  set_objective_goals(std::move(goals));
}

std::string CppnEvolution::best_genome_dot() const {
  if (!best_) return {};
  std::vector<std::string> names;
  for (cppn::CppnInput input : inputs_) names.push_back(cppn::to_string(input));
  return cppn::to_dot(cppn::genome_from_json(best_->genome, "best genome"), names);
}

nlohmann::json CppnEvolution::checkpoint() const {
  nlohmann::json doc = history_and_best_json();
  doc["format"] = "evovox-checkpoint";
  doc["version"] = 1;
  doc["encoding"] = "cppn";
  doc["engine"] = engine_.checkpoint();
  return doc;
}

void CppnEvolution::restore(const nlohmann::json& doc, const std::string& origin) {
  if (!doc.is_object() || doc.value("format", std::string()) != "evovox-checkpoint" ||
      doc.value("encoding", std::string()) != "cppn") {
    throw InputError(origin + ": not an evovox CPPN checkpoint (fields 'format', 'encoding')");
  }
  if (!doc.contains("engine")) throw InputError(origin + ": field '/engine' is missing");
  engine_ = NeatEngine::restore(doc.at("engine"), options_, static_cast<int>(inputs_.size()), decoder_.outputs_needed(), origin);
  restore_history_and_best(doc, engine_.generation(), origin, evaluator_.evaluations(), evaluator_.cache_hits());
  if (best_) {
    const cppn::Genome genome = cppn::genome_from_json(best_->genome, origin + ": field '/best/genome'");
    if (genome.input_count != static_cast<int>(inputs_.size()) || genome.output_count != decoder_.outputs_needed()) {
      throw InputError(origin + ": field '/best/genome': its inputs and outputs do not match this run's CPPNs");
    }
    best_->phenotype = decode(genome);
  }
}

}  // namespace evovox::engines
