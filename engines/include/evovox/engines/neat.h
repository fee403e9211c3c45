#pragma once
// NEAT (Stanley & Miikkulainen 2002) for CPPN genomes: speciation by compatibility distance,
// explicit fitness sharing, tournament selection within species, crossover, structural and
// weight mutations, per-species elitism and stagnation. The engine knows genomes and fitness
// values only; what a genome means is the caller's business.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/cppn/activation.h"
#include "evovox/core/enum_names.h"
#include "evovox/cppn/genome.h"

namespace evovox::engines {

enum class SelectionMode {
  kFitness,  // NEAT as usual
  kRandom,   // the seed's control treatment (7.3.5): same operators, parents drawn at random
  // Multi-objective NEAT (section 3.3.4): inside each species, individuals are ordered by their
  // Pareto front over (fitness, objectives...), ties on a front broken in favour of fitness (the
  // behaviour); offspring shares and the kept champion still come from fitness alone.
  kPareto,
};

// Which engine breeds the genomes.
enum class Encoding {
  kCppn,    // CPPN-NEAT (CppnEvolution)
  kDirect,  // one gene per voxel and output, a genetic algorithm (DirectEvolution)
};

}  // namespace evovox::engines

template <>
struct evovox::core::EnumNames<evovox::engines::SelectionMode> {
  using S = evovox::engines::SelectionMode;
  static constexpr std::array<std::pair<S, std::string_view>, 3> pairs{
      {{S::kFitness, "fitness"}, {S::kRandom, "random"}, {S::kPareto, "pareto"}}};
};
template <>
struct evovox::core::EnumNames<evovox::engines::Encoding> {
  using E = evovox::engines::Encoding;
  static constexpr std::array<std::pair<E, std::string_view>, 2> pairs{{{E::kCppn, "cppn"}, {E::kDirect, "direct"}}};
};

namespace evovox::engines {

struct NeatOptions {
  // Defaults follow Cheney's HyperNEAT settings, the lineage of the seed's runs.
  int population_size = 30;
  // Compatibility distance c1 E / N + c2 D / N + c3 W (excess, disjoint, mean weight
  // difference of matching genes); N is the larger genome's gene count, or 1 when both have
  // fewer than 20 genes (NEAT's convention for small genomes).
  double excess_coefficient = 2.0;
  double disjoint_coefficient = 2.0;
  double weight_coefficient = 1.0;
  // The threshold starts here and moves by threshold_step each generation toward
  // target_species species; it never goes below threshold_step.
  double compatibility_threshold = 6.0;
  double threshold_step = 0.3;
  int target_species = 5;
  // Structural mutation probabilities per offspring.
  double add_node_probability = 0.03;
  double add_connection_probability = 0.05;
  double remove_connection_probability = 0.03;
  double change_activation_probability = 0.05;
  // Weight mutation: with weight_mutation_probability an offspring's weights are mutated; each
  // link then changes with weight_mutation_per_link, by a uniform perturbation in
  // [-weight_perturbation_power, +weight_perturbation_power] or, with weight_replace_probability,
  // by a fresh uniform draw in [-weight_limit, weight_limit]. Weights stay within weight_limit.
  double weight_mutation_probability = 0.8;
  double weight_mutation_per_link = 0.5;
  double weight_perturbation_power = 1.5;
  double weight_replace_probability = 0.1;
  double weight_limit = 3.0;
  // Share of offspring made by mutation alone; the rest by crossover followed by mutation.
  double mutation_only_fraction = 0.25;
  // Parents are picked by tournaments of this size among their species.
  int tournament_size = 2;
  // Only this fraction of each species, best first by selection score (at least one member),
  // may be a parent: NEAT's survival threshold (the paper's implementation and neat-python keep
  // 0.2, then draw parents uniformly: tournament_size 1). 1 keeps every member, evovox's default.
  double survival_fraction = 1.0;
  // A species of at least this many members passes its champion on unchanged.
  int elitism_min_species_size = 5;
  // A species that has not improved for this many generations has its offspring share cut to
  // stagnation_penalty of its fitness share (the species holding the best genome is spared).
  int species_dropoff_age = 15;
  double stagnation_penalty = 0.01;
  // Tries to find a new feed-forward connection before giving up.
  int add_connection_attempts = 20;
  // Hidden nodes draw their activation from here.
  std::vector<cppn::Activation> activations = cppn::chapter7_activations();
  SelectionMode selection = SelectionMode::kFitness;

  bool IsValid(std::string* error) const;
};

struct Individual {
  cppn::Genome genome;
  double fitness = 0.0;  // >= 0, larger is better; set by the caller before evolve()
  int species = -1;
  // Further objectives, each larger-is-better, for SelectionMode::kPareto (set with fitness).
  std::vector<double> objectives = {};
  // Where evolve() got it: indices into the previous generation (one for a copy or a mutant, two
  // for a crossover); empty in the first generation and after a restore. For lineage only.
  std::vector<int> parents = {};
};

// Pareto fronts of `points` (each a vector of larger-is-better values of the same length): 0 for
// the non-dominated, 1 for those dominated only by front 0, and so on.
std::vector<int> pareto_fronts(const std::vector<std::vector<double>>& points);

struct SpeciesRecord {
  int id = 0;
  cppn::Genome representative;
  int members = 0;
  double best_fitness = 0.0;
  int last_improvement = 0;  // generation
};

class NeatEngine {
 public:
  // A population of fully connected genomes (every input to every output) with uniform random
  // weights in [-1, 1] and linear output activations.
  NeatEngine(const NeatOptions& options, int inputs, int outputs, std::uint64_t seed);

  std::vector<Individual>& population() { return population_; }
  const std::vector<Individual>& population() const { return population_; }
  int generation() const { return generation_; }
  const std::vector<SpeciesRecord>& species() const { return species_; }
  double compatibility_threshold() const { return threshold_; }

  // Speciates the evaluated population (fitness set) and replaces it with the next generation.
  void evolve();
  // Groups the current population into species (done by evolve(); also for reports).
  void speciate();
  // After speciate(): the number selection ranks each individual by, larger first (fitness; with
  // kPareto its front inside its species, then its fitness).
  std::vector<double> selection_scores() const;

  // NEAT's variation operators, each usable on its own (as neat-python's and MultiNEAT's are):
  // evolve() composes them; a caller may grow or compare genomes with them directly.
  double compatibility(const cppn::Genome& a, const cppn::Genome& b) const;
  // Matching genes from either parent at random, disjoint and excess genes from the fitter one
  // (`a` when fitness ties); a gene enabled in one parent only is disabled with probability 3/4.
  cppn::Genome crossover(const cppn::Genome& a, double fitness_a, const cppn::Genome& b, double fitness_b);
  void mutate(cppn::Genome& genome);
  bool mutate_add_node(cppn::Genome& genome);
  bool mutate_add_connection(cppn::Genome& genome);
  bool mutate_remove_connection(cppn::Genome& genome);
  void mutate_weights(cppn::Genome& genome);
  bool mutate_activation(cppn::Genome& genome);

  // Restarts the population from one genome (a person's chosen design, a saved champion): the
  // first individual is `genome` itself, every other a mutant of it. Node ids and innovation
  // numbers continue past the genome's own. Throws InputError when its inputs or outputs differ
  // from the engine's or it is not a valid genome.
  void seed_population(const cppn::Genome& genome);

  // Everything needed to continue exactly where the engine stands (including the RNG).
  nlohmann::json checkpoint() const;
  // Validates the whole state against the run (`inputs`, `outputs`, the population size) and
  // the engine's own invariants; throws InputError naming `origin` and the field.
  static NeatEngine restore(const nlohmann::json& doc, const NeatOptions& options, int inputs, int outputs,
                            const std::string& origin);

 private:
  NeatEngine(const NeatOptions& options) : options_(options) {}
  double uniform(double lo, double hi);
  bool chance(double p);
  int pick(int n);
  int tournament(const std::vector<int>& members, const std::vector<double>& score);
  // The order selection uses: fitness, or with kPareto each member's front inside its species
  // (lower first), then fitness, folded into one number.
  std::vector<double> selection_scores(const std::vector<std::vector<int>>& members) const;

  NeatOptions options_;
  std::mt19937_64 rng_;
  cppn::InnovationRecord innovations_;
  std::vector<Individual> population_;
  std::vector<SpeciesRecord> species_;
  int next_species_id_ = 0;
  int generation_ = 0;
  double threshold_ = 6.0;
};

}  // namespace evovox::engines
