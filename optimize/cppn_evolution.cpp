#include "evovox/optimize/cppn_evolution.h"

#include <algorithm>

#include "evovox/cppn/genome_io.h"
#include "evovox/cppn/network.h"
#include "evovox/materials/input_error.h"

namespace evovox::optimize {

CppnEvolution::CppnEvolution(const NeatOptions& neat, std::vector<cppn::CppnInput> inputs, cppn::DecoderSpec decoder,
                             GridSize grid, double voxel_size_m, const Task& task, int threads, std::uint64_t seed)
    : options_(neat),
      inputs_(std::move(inputs)),
      decoder_(std::move(decoder)),
      grid_(grid),
      voxel_size_m_(voxel_size_m),
      input_table_(cppn::input_table(grid, inputs_)),
      pool_(task, threads),
      engine_(neat, static_cast<int>(inputs_.size()), decoder_.outputs_needed(), seed) {
  decoder_.validate();
}

VoxelLayout CppnEvolution::decode(const cppn::Genome& genome) const {
  const cppn::CompiledNetwork network(genome);
  return cppn::decode(decoder_, network.evaluate(input_table_), grid_, voxel_size_m_);
}

const GenerationStats& CppnEvolution::step() {
  std::vector<Individual>& population = engine_.population();
  std::vector<VoxelLayout> phenotypes;
  phenotypes.reserve(population.size());
  for (const Individual& individual : population) phenotypes.push_back(decode(individual.genome));
  const std::vector<Evaluation> evaluations = pool_.evaluate(phenotypes);

  std::vector<double> fitness;
  for (std::size_t k = 0; k < population.size(); ++k) {
    population[k].fitness = evaluations[k].valid ? evaluations[k].fitness : 0.0;
    fitness.push_back(population[k].fitness);
    if (evaluations[k].valid && (!best_ || evaluations[k].fitness > best_->evaluation.fitness)) {
      best_ = BestIndividual{population[k].genome, phenotypes[k], evaluations[k], engine_.generation()};
    }
  }
  GenerationStats stats;
  stats.generation = engine_.generation();
  std::vector<double> sorted = fitness;
  std::sort(sorted.begin(), sorted.end());
  stats.best_fitness = sorted.back();
  const std::size_t n = sorted.size();
  stats.median_fitness = n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  engine_.evolve();  // speciates the evaluated generation, then breeds the next
  stats.species = static_cast<int>(engine_.species().size());
  if (best_) {
    stats.best_ever_fitness = best_->evaluation.fitness;
    stats.best_ever_objectives = best_->evaluation.objectives;
  }
  stats.evaluations = pool_.evaluations();
  stats.cache_hits = pool_.cache_hits();
  history_.push_back(stats);
  return history_.back();
}

nlohmann::json CppnEvolution::checkpoint() const {
  nlohmann::json doc;
  doc["format"] = "evovox-checkpoint";
  doc["version"] = 1;
  doc["engine"] = engine_.checkpoint();
  doc["history"] = nlohmann::json::array();
  for (const GenerationStats& s : history_) {
    doc["history"].push_back({{"generation", s.generation},
                              {"best_fitness", s.best_fitness},
                              {"median_fitness", s.median_fitness},
                              {"species", s.species},
                              {"best_ever_fitness", s.best_ever_fitness},
                              {"best_ever_objectives", s.best_ever_objectives},
                              {"evaluations", s.evaluations},
                              {"cache_hits", s.cache_hits}});
  }
  if (best_) {
    doc["best"] = {{"genome", cppn::to_json(best_->genome)},
                   {"generation", best_->generation},
                   {"fitness", best_->evaluation.fitness},
                   {"objectives", best_->evaluation.objectives},
                   {"measurements", best_->evaluation.measurements}};
  }
  return doc;
}

void CppnEvolution::restore(const nlohmann::json& doc, const std::string& origin) {
  try {
    if (doc.value("format", std::string()) != "evovox-checkpoint") {
      throw InputError(origin + ": not an evovox checkpoint (field 'format')");
    }
    engine_ = NeatEngine::restore(doc.at("engine"), options_, origin);
    history_.clear();
    for (const auto& h : doc.at("history")) {
      GenerationStats s;
      s.generation = h.at("generation").get<int>();
      s.best_fitness = h.at("best_fitness").get<double>();
      s.median_fitness = h.at("median_fitness").get<double>();
      s.species = h.at("species").get<int>();
      s.best_ever_fitness = h.at("best_ever_fitness").get<double>();
      s.best_ever_objectives = h.at("best_ever_objectives").get<std::vector<double>>();
      s.evaluations = h.at("evaluations").get<long>();
      s.cache_hits = h.at("cache_hits").get<long>();
      history_.push_back(s);
    }
    best_.reset();
    if (doc.contains("best")) {
      const auto& b = doc.at("best");
      BestIndividual best;
      best.genome = cppn::genome_from_json(b.at("genome"), origin);
      best.generation = b.at("generation").get<int>();
      best.evaluation.fitness = b.at("fitness").get<double>();
      best.evaluation.objectives = b.at("objectives").get<std::vector<double>>();
      best.evaluation.measurements = b.at("measurements").get<std::vector<double>>();
      best.evaluation.valid = true;
      best.evaluation.status = "ok";
      best.phenotype = decode(best.genome);
      best_ = std::move(best);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": corrupt checkpoint: " + e.what());
  }
}

}  // namespace evovox::optimize
