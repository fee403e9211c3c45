#include "evovox/engines/es_evolution.h"

#include <algorithm>
#include <numeric>
#include <sstream>

#include "evovox/cppn/genome_io.h"
#include "evovox/cppn/network.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::engines {

bool EsOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (parents < 1 || parents > 10000) return fail("parents (mu) must lie in 1..10000");
  if (offspring < parents || offspring > 100000 || offspring % parents != 0) {
    return fail("offspring (lambda) must be a multiple of parents (mu), at most 100000");
  }
  if (!(change_threshold >= 0.0 && change_threshold <= 1.0)) return fail("change_threshold must lie in [0, 1]");
  if (mutation_attempts < 1 || mutation_attempts > 100000) return fail("mutation_attempts must lie in 1..100000");
  if (frozen == Frozen::kBody && protection == Protection::kMorphology) {
    return fail("a frozen body never changes: morphological protection needs the body to evolve");
  }
  if (frozen == Frozen::kControl && protection == Protection::kControl) {
    return fail("a frozen controller never changes: control protection needs the controller to evolve");
  }
  return operators.IsValid(error);
}

namespace {

NeatOptions operator_options(const EsOptions& options) {
  NeatOptions o = options.operators;
  // Its own population holds the run's first genomes: a body and a controller per individual.
  o.population_size = 2 * (options.parents + options.offspring);
  return o;
}

// A closed-loop run's control engine: one first controller per individual (no more genomes than
// that to keep in every checkpoint).
NeatOptions control_operator_options(const EsOptions& options) {
  NeatOptions o = options.operators;
  o.population_size = options.parents + options.offspring;
  return o;
}

EsOptions checked(const EsOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("es options: " + error);
  return options;
}

bool same_phenotype(const VoxelLayout& a, const VoxelLayout& b) {
  return a.materials() == b.materials() && a.control() == b.control() && a.closed_loop() == b.closed_loop();
}

}  // namespace

EsEvolution::EsEvolution(const EsOptions& options, std::vector<cppn::CppnInput> inputs, cppn::DecoderSpec body,
                         cppn::ControlDecoderSpec control, GridSize grid, double voxel_size_m,
                         core::BatchEvaluator& evaluator, std::uint64_t seed, std::function<bool(const VoxelLayout&)> accept)
    : options_(checked(options)),
      inputs_(std::move(inputs)),
      body_decoder_(std::move(body)),
      control_decoder_(control),
      grid_(grid),
      voxel_size_m_(voxel_size_m),
      input_table_(cppn::input_table(grid, inputs_)),
      evaluator_(evaluator),
      accept_(std::move(accept)),
      operators_(operator_options(options_), static_cast<int>(inputs_.size()), 2, seed),
      rng_(seed ^ 0x9e3779b97f4a7c15ULL) {
  body_decoder_.validate();
  control_decoder_.validate();
  if (body_decoder_.outputs_needed() != 2) throw InputError("es: the body decoder must read two outputs");
  if (control_decoder_.outputs_needed() != 2) {
    control_operators_.emplace(control_operator_options(options_), static_cast<int>(inputs_.size()), control_decoder_.outputs_needed(),
                               seed ^ 0x5bd1e995c0ffee11ULL);
  }
  // The first generation: mu + lambda robots of fresh networks, as NEAT starts them.
  const auto& first = operators_.population();
  for (int k = 0; k < options_.parents + options_.offspring; ++k) {
    const cppn::Genome& control = control_operators_ ? control_operators_->population()[static_cast<std::size_t>(k)].genome
                                                     : first[static_cast<std::size_t>(2 * k + 1)].genome;
    population_.push_back({first[static_cast<std::size_t>(2 * k)].genome, control, 0, 0});
  }
}

VoxelLayout EsEvolution::decode(const DualGenome& genome) const {
  VoxelLayout layout =
      cppn::decode(body_decoder_, cppn::CompiledNetwork(genome.body).evaluate(input_table_), grid_, voxel_size_m_);
  cppn::apply_control(control_decoder_, cppn::CompiledNetwork(genome.control).evaluate(input_table_), layout);
  return layout;
}

DualGenome EsEvolution::mutate(const DualGenome& parent, const VoxelLayout& parent_phenotype, bool* body_changed,
                               VoxelLayout* phenotype_out) {
  DualGenome child = parent;
  VoxelLayout phenotype;
  bool body = true;
  for (int attempt = 0; attempt < options_.mutation_attempts; ++attempt) {
    child = parent;
    body = options_.frozen == Frozen::kBody      ? false
           : options_.frozen == Frozen::kControl ? true
                                                 : std::uniform_int_distribution<int>(0, 1)(rng_) == 0;
    cppn::Genome& network = body ? child.body : child.control;
    NeatEngine& ops = body ? operators_ : control_ops();
    // Structural and weight mutations equally likely; a structural one that cannot apply (no new
    // connection left, say) counts as a failed try.
    bool mutated = true;
    if (std::uniform_int_distribution<int>(0, 1)(rng_) == 0) {
      ops.mutate_weights(network);
    } else {
      switch (std::uniform_int_distribution<int>(0, 3)(rng_)) {
        case 0: mutated = ops.mutate_add_node(network); break;
        case 1: mutated = ops.mutate_add_connection(network); break;
        case 2: mutated = ops.mutate_remove_connection(network); break;
        default: mutated = ops.mutate_activation(network); break;
      }
    }
    if (!mutated) continue;
    phenotype = decode(child);
    if (same_phenotype(phenotype, parent_phenotype)) continue;  // a neutral mutation does not count
    if (accept_ && !accept_(phenotype)) continue;
    break;
  }
  if (body_changed) *body_changed = body;
  const bool decoded = !phenotype.materials().empty();  // every try failed before decoding
  if (!decoded) phenotype = decode(child);
  // The age of what changed restarts, if the change is large enough (6.2.10).
  if (decoded) {
    if (body) {
      std::size_t changed = 0;
      for (std::size_t v = 0; v < phenotype.materials().size(); ++v) {
        changed += phenotype.materials()[v] != parent_phenotype.materials()[v] ? 1 : 0;
      }
      if (changed > 0 && static_cast<double>(changed) >= options_.change_threshold * static_cast<double>(grid_.count())) {
        child.body_age = 0;
      }
    } else if (!same_phenotype(phenotype, parent_phenotype)) {
      child.control_age = 0;
    }
  }
  if (phenotype_out) *phenotype_out = std::move(phenotype);
  return child;
}

std::vector<std::size_t> EsEvolution::select(const std::vector<double>& fitness, const std::vector<int>& ages) const {
  std::vector<std::size_t> order(fitness.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  // Fitness first; equal fitness: the younger, then the earlier (parents before their mutants).
  const auto by_fitness = [&](std::size_t a, std::size_t b) {
    if (fitness[a] != fitness[b]) return fitness[a] > fitness[b];
    if (ages[a] != ages[b]) return ages[a] < ages[b];
    return a < b;
  };
  if (options_.protection == Protection::kNone) {
    std::stable_sort(order.begin(), order.end(), by_fitness);
  } else {
    std::vector<std::vector<double>> points;
    for (std::size_t k = 0; k < fitness.size(); ++k) points.push_back({fitness[k], -static_cast<double>(ages[k])});
    const std::vector<int> fronts = pareto_fronts(points);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      if (fronts[a] != fronts[b]) return fronts[a] < fronts[b];
      return by_fitness(a, b);
    });
  }
  order.resize(std::min(order.size(), static_cast<std::size_t>(options_.parents)));
  return order;
}

const core::GenerationStats& EsEvolution::step() {
  if (phenotypes_.size() != population_.size()) {  // the first generation, or a restored one
    phenotypes_.resize(population_.size());
    evaluator_.parallel_for(population_.size(), [&](std::size_t k) { phenotypes_[k] = decode(population_[k]); });
  }
  const std::vector<VoxelLayout>& phenotypes = phenotypes_;
  const std::vector<core::Evaluation> evaluations = evaluator_.evaluate(phenotypes);
  update_best(generation_, phenotypes, evaluations, [&](std::size_t k) {
    return nlohmann::json{{"body", cppn::to_json(population_[k].body)},
                          {"control", cppn::to_json(population_[k].control)},
                          {"body_age", population_[k].body_age},
                          {"control_age", population_[k].control_age}};
  });
  append_stats(generation_, evaluations, 1, evaluator_.evaluations(), evaluator_.cache_hits());
  // The best robot's body age this generation (chapter 5: how old the winning morphology is).
  {
    std::size_t best = 0;
    for (std::size_t k = 1; k < evaluations.size(); ++k) {
      const double f = evaluations[k].valid ? evaluations[k].fitness : 0.0;
      const double g = evaluations[best].valid ? evaluations[best].fitness : 0.0;
      if (f > g) best = k;
    }
    best_body_age_.push_back(population_[best].body_age);
  }

  // Survivors: from everyone evaluated ((mu + lambda)) or from the mutants only ((mu, lambda),
  // after the first generation, whose individuals are all new).
  const std::size_t mu = static_cast<std::size_t>(options_.parents);
  const std::size_t first_candidate = options_.plus || generation_ == 0 ? 0 : mu;
  std::vector<double> fitness;
  std::vector<int> ages;
  for (std::size_t k = first_candidate; k < population_.size(); ++k) {
    fitness.push_back(evaluations[k].valid ? evaluations[k].fitness : 0.0);
    ages.push_back(options_.protection == Protection::kControl ? population_[k].control_age : population_[k].body_age);
  }
  const std::vector<std::size_t> chosen = select(fitness, ages);
  std::vector<DualGenome> next;
  std::vector<VoxelLayout> next_phenotypes;
  for (std::size_t c : chosen) {
    next.push_back(population_[first_candidate + c]);
    next_phenotypes.push_back(phenotypes[first_candidate + c]);
  }
  for (DualGenome& survivor : next) {
    ++survivor.body_age;
    ++survivor.control_age;
  }
  // Each survivor makes lambda / mu mutants, in turn.
  const std::size_t survivors = next.size();
  for (int m = 0; m < options_.offspring; ++m) {
    const std::size_t parent = static_cast<std::size_t>(m) % survivors;
    VoxelLayout phenotype;
    next.push_back(mutate(next[parent], next_phenotypes[parent], nullptr, &phenotype));
    next_phenotypes.push_back(std::move(phenotype));
  }
  population_ = std::move(next);
  phenotypes_ = std::move(next_phenotypes);
  ++generation_;
  return history_.back();
}

nlohmann::json EsEvolution::checkpoint() const {
  nlohmann::json doc = history_and_best_json();
  doc["format"] = "evovox-checkpoint";
  doc["version"] = 1;
  doc["encoding"] = "es";
  std::ostringstream rng;
  rng << rng_;
  nlohmann::json population = nlohmann::json::array();
  for (const DualGenome& g : population_) {
    population.push_back({{"body", cppn::to_json(g.body)},
                          {"control", cppn::to_json(g.control)},
                          {"body_age", g.body_age},
                          {"control_age", g.control_age}});
  }
  doc["engine"] = {{"generation", generation_},
                   {"rng", rng.str()},
                   {"operators", operators_.checkpoint()},
                   {"population", population},
                   {"best_body_age", best_body_age_}};
  if (control_operators_) doc["engine"]["control_operators"] = control_operators_->checkpoint();
  return doc;
}

void EsEvolution::restore(const nlohmann::json& doc, const std::string& origin) {
  if (!doc.is_object() || doc.value("format", std::string()) != "evovox-checkpoint" ||
      doc.value("encoding", std::string()) != "es") {
    throw InputError(origin + ": not an evovox evolution-strategy checkpoint (fields 'format', 'encoding')");
  }
  const auto bad = [&](const std::string& field, const std::string& why) {
    return InputError(origin + ": field '" + field + "': " + why);
  };
  if (!doc.contains("engine") || !doc.at("engine").is_object()) throw bad("/engine", "missing");
  const nlohmann::json& e = doc.at("engine");
  try {
    const int generation = e.at("generation").get<int>();
    if (generation < 0 || generation > core::kMaxGenerations) throw bad("/engine/generation", "out of range");
    std::mt19937_64 rng;
    std::istringstream rng_text(e.at("rng").get<std::string>());
    rng_text >> rng;
    if (rng_text.fail()) throw bad("/engine/rng", "not a generator state");
    NeatEngine operators = NeatEngine::restore(e.at("operators"), operator_options(options_),
                                               static_cast<int>(inputs_.size()), 2, origin + ": /engine/operators");
    std::optional<NeatEngine> control_operators;
    if (control_decoder_.outputs_needed() != 2) {
      if (!e.contains("control_operators")) throw bad("/engine/control_operators", "missing (a closed-loop run's)");
      control_operators.emplace(NeatEngine::restore(e.at("control_operators"), control_operator_options(options_),
                                                    static_cast<int>(inputs_.size()), control_decoder_.outputs_needed(),
                                                    origin + ": /engine/control_operators"));
    } else if (e.contains("control_operators")) {
      throw bad("/engine/control_operators", "a closed-loop run's checkpoint: resume it with its controller");
    }
    std::vector<DualGenome> population;
    const auto genome = [&](const nlohmann::json& j, const std::string& field, int outputs) {
      cppn::Genome g = cppn::genome_from_json(j, origin + ": field '" + field + "'");
      if (g.input_count != static_cast<int>(inputs_.size()) || g.output_count != outputs) {
        throw bad(field, "its inputs and outputs do not match this run's networks");
      }
      return g;
    };
    const nlohmann::json& list = e.at("population");
    const std::size_t expected = static_cast<std::size_t>(options_.parents + options_.offspring);
    if (!list.is_array() || list.size() != expected) {
      throw bad("/engine/population", "must hold parents + offspring = " + std::to_string(expected) + " genomes");
    }
    for (std::size_t k = 0; k < list.size(); ++k) {
      const std::string at = "/engine/population/" + std::to_string(k);
      DualGenome g{genome(list[k].at("body"), at + "/body", 2),
                   genome(list[k].at("control"), at + "/control", control_decoder_.outputs_needed()),
                   list[k].at("body_age").get<int>(), list[k].at("control_age").get<int>()};
      if (g.body_age < 0 || g.control_age < 0 || g.body_age > generation || g.control_age > generation) {
        throw bad(at, "ages must lie in 0..generation");
      }
      population.push_back(std::move(g));
    }
    std::vector<int> best_ages = e.at("best_body_age").get<std::vector<int>>();
    if (best_ages.size() != static_cast<std::size_t>(generation)) {
      throw bad("/engine/best_body_age", "must hold one age per generation");
    }
    operators_ = std::move(operators);
    control_operators_ = std::move(control_operators);
    rng_ = rng;
    generation_ = generation;
    population_ = std::move(population);
    phenotypes_.clear();  // decoded at the next step
    best_body_age_ = std::move(best_ages);
  } catch (const nlohmann::json::exception& ex) {
    throw InputError(origin + ": corrupt checkpoint: " + describe_json_error(ex));
  }
  restore_history_and_best(doc, generation_, origin, evaluator_.evaluations(), evaluator_.cache_hits());
  if (best_) {
    try {
      const DualGenome g{cppn::genome_from_json(best_->genome.at("body"), origin + ": field '/best/genome/body'"),
                         cppn::genome_from_json(best_->genome.at("control"), origin + ": field '/best/genome/control'"),
                         0, 0};
      if (g.body.input_count != static_cast<int>(inputs_.size()) || g.control.input_count != static_cast<int>(inputs_.size())) {
        throw InputError(origin + ": field '/best/genome': its inputs do not match this run's networks");
      }
      best_->phenotype = decode(g);
    } catch (const nlohmann::json::exception& ex) {
      throw InputError(origin + ": corrupt checkpoint: " + describe_json_error(ex));
    }
  }
}

}  // namespace evovox::engines
