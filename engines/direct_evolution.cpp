#include "evovox/engines/direct_evolution.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>

#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::engines {

bool DirectOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (population_size < 2) return fail("population_size must be >= 2");
  if (mutation_rate < 0 || mutation_rate > 1) return fail("mutation_rate must lie in [0, 1] (0 = 1 / genes)");
  if (!(mutation_sigma > 0)) return fail("mutation_sigma must be > 0");
  if (crossover_probability < 0 || crossover_probability > 1) return fail("crossover_probability must lie in [0, 1]");
  if (tournament_size < 1) return fail("tournament_size must be >= 1");
  if (elites < 0 || elites >= population_size) return fail("elites must lie in 0..population_size-1");
  return true;
}

DirectEvolution::DirectEvolution(const DirectOptions& options, cppn::DecoderSpec decoder, GridSize grid,
                                 double voxel_size_m, core::BatchEvaluator& evaluator, std::uint64_t seed)
    : options_(options),
      decoder_(std::move(decoder)),
      grid_(grid),
      voxel_size_m_(voxel_size_m),
      outputs_(decoder_.outputs_needed()),
      evaluator_(evaluator),
      rng_(seed) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("direct encoding options: " + error);
  decoder_.validate();
  const std::size_t genes = grid.count() * static_cast<std::size_t>(outputs_);
  for (int k = 0; k < options.population_size; ++k) {
    std::vector<double> g(genes);
    for (double& v : g) v = uniform(-1.0, 1.0);
    population_.push_back(std::move(g));
  }
}

double DirectEvolution::uniform(double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng_() >> 11) * 0x1.0p-53);
}

// Box-Muller from our own uniform draws: the same numbers on every platform.
double DirectEvolution::gaussian() {
  const double u1 = std::max(uniform(0.0, 1.0), 1e-300);
  const double u2 = uniform(0.0, 1.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

int DirectEvolution::pick(int n) { return static_cast<int>(rng_() % static_cast<std::uint64_t>(n)); }

int DirectEvolution::select(const std::vector<double>& fitness) {
  const int n = static_cast<int>(fitness.size());
  int best = pick(n);
  if (options_.selection == SelectionMode::kRandom) return best;
  for (int t = 1; t < options_.tournament_size; ++t) {
    const int other = pick(n);
    if (fitness[static_cast<std::size_t>(other)] > fitness[static_cast<std::size_t>(best)]) best = other;
  }
  return best;
}

VoxelLayout DirectEvolution::decode(const std::vector<double>& genes) const {
  // Genes are stored voxel by voxel, the outputs of one voxel together.
  const Eigen::Map<const Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> outputs(
      genes.data(), static_cast<Eigen::Index>(grid_.count()), outputs_);
  return cppn::decode(decoder_, outputs, grid_, voxel_size_m_);
}

nlohmann::json DirectEvolution::genes_json(const std::vector<double>& genes) const {
  return {{"encoding", "direct"}, {"outputs", outputs_}, {"genes", genes}};
}

const core::GenerationStats& DirectEvolution::step() {
  std::vector<VoxelLayout> phenotypes;
  for (const auto& g : population_) phenotypes.push_back(decode(g));
  const std::vector<core::Evaluation> evaluations = evaluator_.evaluate(phenotypes);
  std::vector<double> fitness;
  for (const core::Evaluation& e : evaluations) fitness.push_back(e.valid ? e.fitness : 0.0);
  update_best(generation_, phenotypes, evaluations, [&](std::size_t k) { return genes_json(population_[k]); });
  append_stats(generation_, evaluations, 1, evaluator_.evaluations(), evaluator_.cache_hits());

  const std::size_t genes = population_.front().size();
  const double rate = options_.mutation_rate > 0.0 ? options_.mutation_rate : 1.0 / static_cast<double>(genes);
  std::vector<std::vector<double>> next;
  if (options_.selection == SelectionMode::kFitness) {
    std::vector<int> order(population_.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return fitness[static_cast<std::size_t>(a)] > fitness[static_cast<std::size_t>(b)]; });
    for (int e = 0; e < options_.elites; ++e) next.push_back(population_[static_cast<std::size_t>(order[static_cast<std::size_t>(e)])]);
  }
  while (static_cast<int>(next.size()) < options_.population_size) {
    std::vector<double> child = population_[static_cast<std::size_t>(select(fitness))];
    if (uniform(0.0, 1.0) < options_.crossover_probability) {
      const std::vector<double>& other = population_[static_cast<std::size_t>(select(fitness))];
      for (std::size_t i = 0; i < genes; ++i) {
        if (rng_() & 1u) child[i] = other[i];
      }
    }
    for (double& v : child) {
      if (uniform(0.0, 1.0) < rate) v = std::clamp(v + options_.mutation_sigma * gaussian(), -1.0, 1.0);
    }
    next.push_back(std::move(child));
  }
  population_ = std::move(next);
  ++generation_;
  return history_.back();
}

nlohmann::json DirectEvolution::checkpoint() const {
  nlohmann::json doc = history_and_best_json();
  doc["format"] = "evovox-checkpoint";
  doc["version"] = 1;
  doc["encoding"] = "direct";
  std::ostringstream rng_state;
  rng_state << rng_;
  doc["rng"] = rng_state.str();
  doc["generation"] = generation_;
  doc["population"] = population_;
  return doc;
}

void DirectEvolution::restore(const nlohmann::json& doc, const std::string& origin) {
  if (!doc.is_object() || doc.value("format", std::string()) != "evovox-checkpoint" ||
      doc.value("encoding", std::string()) != "direct") {
    throw InputError(origin + ": not an evovox direct-encoding checkpoint (fields 'format', 'encoding')");
  }
  const std::size_t genes = grid_.count() * static_cast<std::size_t>(outputs_);
  // A genome is `genes` numbers in [-1, 1] (mutation clamps to that range).
  const auto genome_at = [&](const nlohmann::json& list, const std::string& pointer) {
    const std::string where = origin + ": field '" + pointer + "'";
    const auto gene = [&](std::size_t i) { return origin + ": field '" + pointer + "/" + std::to_string(i) + "'"; };
    if (!list.is_array()) throw InputError(where + " must be an array of genes");
    if (list.size() != genes) {
      throw InputError(where + " has " + std::to_string(list.size()) + " genes but this grid needs " + std::to_string(genes) +
                       " (" + std::to_string(grid_.count()) + " voxels x " + std::to_string(outputs_) + ")");
    }
    std::vector<double> g(genes);
    for (std::size_t i = 0; i < genes; ++i) g[i] = json_number(list[i], gene(i), -1.0, 1.0);
    return g;
  };
  try {
    std::istringstream rng_state(doc.at("rng").get<std::string>());
    rng_state >> rng_;
    if (!rng_state) throw InputError(origin + ": field '/rng' is not a generator state");
    generation_ = json_int(doc.at("generation"), origin + ": field '/generation'", 0, core::kMaxGenerations);
    const auto& population = doc.at("population");
    if (!population.is_array() || population.size() != static_cast<std::size_t>(options_.population_size)) {
      throw InputError(origin + ": field '/population' must hold " + std::to_string(options_.population_size) +
                       " genomes (the population size)");
    }
    population_.clear();
    for (std::size_t k = 0; k < population.size(); ++k) population_.push_back(genome_at(population[k], "/population/" + std::to_string(k)));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": corrupt checkpoint: " + describe_json_error(e));
  }
  restore_history_and_best(doc, generation_, origin, evaluator_.evaluations(), evaluator_.cache_hits());
  if (best_) {
    if (!best_->genome.is_object() || !best_->genome.contains("genes")) {
      throw InputError(origin + ": field '/best/genome' must be an object with 'genes'");
    }
    best_->phenotype = decode(genome_at(best_->genome.at("genes"), "/best/genome/genes"));
  }
}

}  // namespace evovox::engines
