#include "evovox/engines/neat.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <set>
#include <sstream>

#include "evovox/core/evolution.h"
#include "evovox/cppn/genome_io.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::engines {

using cppn::ConnectionGene;
using cppn::Genome;
using cppn::NodeGene;
using cppn::NodeKind;

bool NeatOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  auto probability = [](double p) { return p >= 0.0 && p <= 1.0; };
  if (population_size < 2 || population_size > 100000) return fail("population_size must lie in 2..100000");
  if (excess_coefficient < 0 || disjoint_coefficient < 0 || weight_coefficient < 0) {
    return fail("compatibility coefficients must be >= 0");
  }
  if (!(compatibility_threshold > 0) || !(threshold_step >= 0)) return fail("compatibility threshold must be > 0, step >= 0");
  if (target_species < 1) return fail("target_species must be >= 1");
  for (double p : {add_node_probability, add_connection_probability, remove_connection_probability,
                   change_activation_probability, weight_mutation_probability, weight_mutation_per_link,
                   weight_replace_probability, mutation_only_fraction, stagnation_penalty}) {
    if (!probability(p)) return fail("probabilities and fractions must lie in [0, 1]");
  }
  if (!(weight_limit > 0) || !(weight_perturbation_power >= 0)) return fail("weight_limit must be > 0, power >= 0");
  if (tournament_size < 1) return fail("tournament_size must be >= 1");
  if (!(survival_fraction > 0.0 && survival_fraction <= 1.0)) return fail("survival_fraction must lie in (0, 1]");
  if (species_dropoff_age < 1) return fail("species_dropoff_age must be >= 1");
  if (activations.empty()) return fail("activations must not be empty");
  return true;
}

NeatEngine::NeatEngine(const NeatOptions& options, int inputs, int outputs, std::uint64_t seed)
    : options_(options), rng_(seed), innovations_(inputs + outputs, 0), threshold_(options.compatibility_threshold) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("NEAT options: " + error);
  Genome base;
  base.input_count = inputs;
  base.output_count = outputs;
  for (int i = 0; i < inputs; ++i) base.nodes.push_back({i, NodeKind::kInput, cppn::Activation::kLinear});
  for (int o = 0; o < outputs; ++o) base.nodes.push_back({inputs + o, NodeKind::kOutput, cppn::Activation::kLinear});
  for (int i = 0; i < inputs; ++i)
    for (int o = 0; o < outputs; ++o) base.connections.push_back({innovations_.connection_innovation(i, inputs + o), i, inputs + o, 0.0, true});
  for (int k = 0; k < options.population_size; ++k) {
    Individual individual{base, 0.0, -1};
    for (ConnectionGene& c : individual.genome.connections) c.weight = uniform(-1.0, 1.0);
    population_.push_back(std::move(individual));
  }
  innovations_.new_generation();
}

double NeatEngine::uniform(double lo, double hi) {
  // 53 random bits: the same draws on every platform, unlike std::uniform_real_distribution.
  const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

bool NeatEngine::chance(double p) { return uniform(0.0, 1.0) < p; }

int NeatEngine::pick(int n) {
  assert(n > 0);
  return static_cast<int>(rng_() % static_cast<std::uint64_t>(n));
}

int NeatEngine::tournament(const std::vector<int>& members, const std::vector<double>& score) {
  int best = members[static_cast<std::size_t>(pick(static_cast<int>(members.size())))];
  for (int t = 1; t < options_.tournament_size; ++t) {
    const int other = members[static_cast<std::size_t>(pick(static_cast<int>(members.size())))];
    if (score[static_cast<std::size_t>(other)] > score[static_cast<std::size_t>(best)]) best = other;
  }
  return best;
}

std::vector<int> pareto_fronts(const std::vector<std::vector<double>>& points) {
  const std::size_t n = points.size();
  const auto dominates = [&](std::size_t a, std::size_t b) {
    bool better = false;
    for (std::size_t d = 0; d < points[a].size(); ++d) {
      if (points[a][d] < points[b][d]) return false;
      better = better || points[a][d] > points[b][d];
    }
    return better;
  };
  std::vector<int> front(n, -1);
  std::size_t placed = 0;
  for (int f = 0; placed < n; ++f) {
    std::vector<std::size_t> now;
    for (std::size_t a = 0; a < n; ++a) {
      if (front[a] >= 0) continue;
      bool dominated = false;
      // Dominated by a point not yet placed (this round's are placed after the loop).
      for (std::size_t b = 0; b < n && !dominated; ++b) dominated = b != a && front[b] < 0 && dominates(b, a);
      if (!dominated) now.push_back(a);
    }
    for (std::size_t a : now) front[a] = f;
    placed += now.size();
  }
  return front;
}

std::vector<double> NeatEngine::selection_scores() const {
  std::vector<std::vector<int>> members(species_.size());
  for (std::size_t k = 0; k < population_.size(); ++k) {
    for (std::size_t s = 0; s < species_.size(); ++s) {
      if (population_[k].species == species_[s].id) members[s].push_back(static_cast<int>(k));
    }
  }
  return selection_scores(members);
}

std::vector<double> NeatEngine::selection_scores(const std::vector<std::vector<int>>& members) const {
  std::vector<double> score(population_.size());
  for (std::size_t k = 0; k < population_.size(); ++k) score[k] = population_[k].fitness;
  if (options_.selection != SelectionMode::kPareto) return score;
  double top = 0.0;
  for (const Individual& i : population_) top = std::max(top, i.fitness);
  for (const std::vector<int>& group : members) {
    std::vector<std::vector<double>> points;
    for (int k : group) {
      const Individual& i = population_[static_cast<std::size_t>(k)];
      std::vector<double> p{i.fitness};
      p.insert(p.end(), i.objectives.begin(), i.objectives.end());
      points.push_back(std::move(p));
    }
    const std::vector<int> front = pareto_fronts(points);
    // Front f spans (-f (top + 1), -f (top + 1) + top]: every member of a lower front ranks
    // above every member of a higher one, and fitness orders each front.
    for (std::size_t m = 0; m < group.size(); ++m) {
      const std::size_t k = static_cast<std::size_t>(group[m]);
      score[k] = -static_cast<double>(front[m]) * (top + 1.0) + population_[k].fitness;
    }
  }
  return score;
}

double NeatEngine::compatibility(const Genome& a, const Genome& b) const {
  const auto& ca = a.connections;
  const auto& cb = b.connections;
  const int max_a = ca.empty() ? -1 : ca.back().innovation;
  const int max_b = cb.empty() ? -1 : cb.back().innovation;
  std::size_t i = 0, j = 0;
  int excess = 0, disjoint = 0, matching = 0;
  double weight_difference = 0.0;
  while (i < ca.size() || j < cb.size()) {
    if (i < ca.size() && j < cb.size() && ca[i].innovation == cb[j].innovation) {
      weight_difference += std::abs(ca[i].weight - cb[j].weight);
      ++matching;
      ++i;
      ++j;
    } else if (j >= cb.size() || (i < ca.size() && ca[i].innovation < cb[j].innovation)) {
      (ca[i].innovation > max_b ? excess : disjoint) += 1;
      ++i;
    } else {
      (cb[j].innovation > max_a ? excess : disjoint) += 1;
      ++j;
    }
  }
  const std::size_t larger = std::max(ca.size(), cb.size());
  const double n = larger < 20 ? 1.0 : static_cast<double>(larger);
  const double mean_weight = matching > 0 ? weight_difference / matching : 0.0;
  return options_.excess_coefficient * excess / n + options_.disjoint_coefficient * disjoint / n +
         options_.weight_coefficient * mean_weight;
}

Genome NeatEngine::crossover(const Genome& a, double fitness_a, const Genome& b, double fitness_b) {
  const bool a_fitter = fitness_a >= fitness_b;
  const Genome& fit = a_fitter ? a : b;
  const Genome& other = a_fitter ? b : a;
  Genome child;
  child.input_count = fit.input_count;
  child.output_count = fit.output_count;
  std::size_t j = 0;
  for (const ConnectionGene& gene : fit.connections) {
    while (j < other.connections.size() && other.connections[j].innovation < gene.innovation) ++j;
    ConnectionGene inherited = gene;
    if (j < other.connections.size() && other.connections[j].innovation == gene.innovation) {
      const ConnectionGene& match = other.connections[j];
      if (chance(0.5)) inherited = match;
      // NEAT: a gene disabled in one parent stays disabled with probability 3/4 (disabled in
      // both, it stays disabled, so that identical parents give an identical child).
      if (gene.enabled != match.enabled) inherited.enabled = !chance(0.75);
    }
    child.connections.push_back(inherited);
  }
  for (const NodeGene& node : fit.nodes) {
    const bool fixed = node.kind != NodeKind::kHidden;
    const bool used = std::any_of(child.connections.begin(), child.connections.end(),
                                  [&](const ConnectionGene& c) { return c.from == node.id || c.to == node.id; });
    if (fixed || used) child.nodes.push_back(node);
  }
  return child;
}

bool NeatEngine::mutate_add_node(Genome& genome) {
  std::vector<std::size_t> enabled;
  for (std::size_t k = 0; k < genome.connections.size(); ++k) {
    if (genome.connections[k].enabled) enabled.push_back(k);
  }
  if (enabled.empty()) return false;
  ConnectionGene& split_gene = genome.connections[enabled[static_cast<std::size_t>(pick(static_cast<int>(enabled.size())))]];
  const cppn::InnovationRecord::Split split = innovations_.split(split_gene);
  if (genome.find_node(split.node_id) != nullptr) return false;
  split_gene.enabled = false;
  const ConnectionGene in{split.in_innovation, split_gene.from, split.node_id, 1.0, true};
  const ConnectionGene out{split.out_innovation, split.node_id, split_gene.to, split_gene.weight, true};
  const cppn::Activation activation =
      options_.activations[static_cast<std::size_t>(pick(static_cast<int>(options_.activations.size())))];
  genome.nodes.push_back({split.node_id, NodeKind::kHidden, activation});
  genome.connections.push_back(in);
  genome.connections.push_back(out);
  std::sort(genome.nodes.begin(), genome.nodes.end(), [](const NodeGene& x, const NodeGene& y) { return x.id < y.id; });
  std::sort(genome.connections.begin(), genome.connections.end(),
            [](const ConnectionGene& x, const ConnectionGene& y) { return x.innovation < y.innovation; });
  return true;
}

bool NeatEngine::mutate_add_connection(Genome& genome) {
  std::vector<int> sources, targets;
  for (const NodeGene& n : genome.nodes) {
    if (n.kind != NodeKind::kOutput) sources.push_back(n.id);
    if (n.kind != NodeKind::kInput) targets.push_back(n.id);
  }
  for (int attempt = 0; attempt < options_.add_connection_attempts; ++attempt) {
    const int from = sources[static_cast<std::size_t>(pick(static_cast<int>(sources.size())))];
    const int to = targets[static_cast<std::size_t>(pick(static_cast<int>(targets.size())))];
    if (from == to || genome.has_connection(from, to) || genome.reaches(to, from)) continue;
    genome.connections.push_back({innovations_.connection_innovation(from, to), from, to, uniform(-1.0, 1.0), true});
    std::sort(genome.connections.begin(), genome.connections.end(),
              [](const ConnectionGene& x, const ConnectionGene& y) { return x.innovation < y.innovation; });
    return true;
  }
  return false;
}

bool NeatEngine::mutate_remove_connection(Genome& genome) {
  if (genome.connections.empty()) return false;
  genome.connections.erase(genome.connections.begin() + pick(static_cast<int>(genome.connections.size())));
  // Drop hidden nodes left without any connection.
  std::erase_if(genome.nodes, [&](const NodeGene& n) {
    return n.kind == NodeKind::kHidden &&
           std::none_of(genome.connections.begin(), genome.connections.end(),
                        [&](const ConnectionGene& c) { return c.from == n.id || c.to == n.id; });
  });
  return true;
}

void NeatEngine::mutate_weights(Genome& genome) {
  for (ConnectionGene& c : genome.connections) {
    if (!chance(options_.weight_mutation_per_link)) continue;
    if (chance(options_.weight_replace_probability)) {
      c.weight = uniform(-options_.weight_limit, options_.weight_limit);
    } else {
      c.weight += uniform(-options_.weight_perturbation_power, options_.weight_perturbation_power);
    }
    c.weight = std::clamp(c.weight, -options_.weight_limit, options_.weight_limit);
  }
}

bool NeatEngine::mutate_activation(Genome& genome) {
  std::vector<std::size_t> candidates;
  for (std::size_t k = 0; k < genome.nodes.size(); ++k) {
    if (genome.nodes[k].kind != NodeKind::kInput) candidates.push_back(k);
  }
  if (candidates.empty()) return false;
  NodeGene& node = genome.nodes[candidates[static_cast<std::size_t>(pick(static_cast<int>(candidates.size())))]];
  node.activation = options_.activations[static_cast<std::size_t>(pick(static_cast<int>(options_.activations.size())))];
  return true;
}

void NeatEngine::mutate(Genome& genome) {
  if (chance(options_.add_node_probability)) mutate_add_node(genome);
  if (chance(options_.add_connection_probability)) mutate_add_connection(genome);
  if (chance(options_.remove_connection_probability)) mutate_remove_connection(genome);
  if (chance(options_.weight_mutation_probability)) mutate_weights(genome);
  if (chance(options_.change_activation_probability)) mutate_activation(genome);
}

void NeatEngine::speciate() {
  for (SpeciesRecord& s : species_) s.members = 0;
  for (Individual& individual : population_) {
    individual.species = -1;
    for (SpeciesRecord& s : species_) {
      if (compatibility(individual.genome, s.representative) < threshold_) {
        individual.species = s.id;
        ++s.members;
        break;
      }
    }
    if (individual.species < 0) {
      species_.push_back({next_species_id_++, individual.genome, 1, 0.0, generation_});
      individual.species = species_.back().id;
    }
  }
  std::erase_if(species_, [](const SpeciesRecord& s) { return s.members == 0; });
  for (SpeciesRecord& s : species_) {
    std::vector<int> members;
    double best = 0.0;
    for (std::size_t k = 0; k < population_.size(); ++k) {
      if (population_[k].species != s.id) continue;
      members.push_back(static_cast<int>(k));
      best = std::max(best, population_[k].fitness);
    }
    if (best > s.best_fitness) {
      s.best_fitness = best;
      s.last_improvement = generation_;
    }
    s.representative = population_[static_cast<std::size_t>(members[static_cast<std::size_t>(pick(static_cast<int>(members.size())))])].genome;
  }
  const int count = static_cast<int>(species_.size());
  if (count < options_.target_species) threshold_ -= options_.threshold_step;
  if (count > options_.target_species) threshold_ += options_.threshold_step;
  threshold_ = std::max(threshold_, std::max(options_.threshold_step, 1e-3));
}

void NeatEngine::evolve() {
  speciate();
  const bool by_fitness = options_.selection != SelectionMode::kRandom;
  const std::size_t species_count = species_.size();
  std::vector<std::vector<int>> members(species_count);
  for (std::size_t k = 0; k < population_.size(); ++k) {
    for (std::size_t s = 0; s < species_count; ++s) {
      if (population_[k].species == species_[s].id) members[s].push_back(static_cast<int>(k));
    }
  }
  int champion = 0;
  for (std::size_t k = 1; k < population_.size(); ++k) {
    if (population_[k].fitness > population_[static_cast<std::size_t>(champion)].fitness) champion = static_cast<int>(k);
  }
  const int champion_species = population_[static_cast<std::size_t>(champion)].species;
  const std::vector<double> score = selection_scores(members);

  std::vector<Individual> next;
  next.reserve(population_.size());
  int slots = options_.population_size;
  if (by_fitness) {
    next.push_back({population_[static_cast<std::size_t>(champion)].genome, 0.0, -1, {}, {champion}});
    --slots;
  }
  // Offspring shares: explicit fitness sharing (sum of f / |species| = species mean), cut for
  // stagnant species; the control treatment shares by species size alone.
  std::vector<double> share(species_count, 0.0);
  for (std::size_t s = 0; s < species_count; ++s) {
    if (!by_fitness) {
      share[s] = static_cast<double>(members[s].size());
      continue;
    }
    double sum = 0.0;
    for (int k : members[s]) sum += population_[static_cast<std::size_t>(k)].fitness;
    share[s] = sum / static_cast<double>(members[s].size());
    const bool stagnant = generation_ - species_[s].last_improvement >= options_.species_dropoff_age;
    if (stagnant && species_[s].id != champion_species) share[s] *= options_.stagnation_penalty;
  }
  double total = std::accumulate(share.begin(), share.end(), 0.0);
  if (!(total > 0.0)) {
    for (std::size_t s = 0; s < species_count; ++s) share[s] = static_cast<double>(members[s].size());
    total = static_cast<double>(population_.size());
  }
  // Largest-remainder rounding: deterministic and sums to `slots`.
  std::vector<int> offspring(species_count, 0);
  std::vector<std::pair<double, std::size_t>> remainders;
  int assigned = 0;
  for (std::size_t s = 0; s < species_count; ++s) {
    const double exact = share[s] / total * slots;
    offspring[s] = static_cast<int>(std::floor(exact));
    assigned += offspring[s];
    remainders.push_back({exact - offspring[s], s});
  }
  std::stable_sort(remainders.begin(), remainders.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  for (std::size_t r = 0; assigned < slots; ++r, ++assigned) ++offspring[remainders[r % remainders.size()].second];

  for (std::size_t s = 0; s < species_count; ++s) {
    int remaining = offspring[s];
    const std::vector<int>& group = members[s];
    if (remaining == 0) continue;
    if (by_fitness && static_cast<int>(group.size()) >= options_.elitism_min_species_size &&
        species_[s].id != champion_species) {
      int best = group.front();
      for (int k : group) {
        if (score[static_cast<std::size_t>(k)] > score[static_cast<std::size_t>(best)]) best = k;
      }
      next.push_back({population_[static_cast<std::size_t>(best)].genome, 0.0, -1, {}, {best}});
      --remaining;
    }
    // The members that may be parents: all, or the best survival_fraction of them (ties keep
    // population order, so the draw depends on the seed alone).
    std::vector<int> survivors;
    if (by_fitness && options_.survival_fraction < 1.0) {
      survivors = group;
      std::stable_sort(survivors.begin(), survivors.end(), [&](int x, int y) {
        return score[static_cast<std::size_t>(x)] > score[static_cast<std::size_t>(y)];
      });
      const auto keep = static_cast<std::size_t>(std::ceil(options_.survival_fraction * static_cast<double>(group.size())));
      survivors.resize(std::max<std::size_t>(1, keep));
    }
    const std::vector<int>& parents_pool = survivors.empty() ? group : survivors;
    auto select = [&]() {
      return by_fitness ? tournament(parents_pool, score)
                        : group[static_cast<std::size_t>(pick(static_cast<int>(group.size())))];
    };
    for (; remaining > 0; --remaining) {
      Genome child;
      std::vector<int> parents;
      if (group.size() == 1 || chance(options_.mutation_only_fraction)) {
        const int p = select();
        child = population_[static_cast<std::size_t>(p)].genome;
        parents = {p};
      } else {
        const int p1 = select();
        int p2 = select();
        for (int retry = 0; retry < 3 && p2 == p1; ++retry) p2 = select();
        const Individual& a = population_[static_cast<std::size_t>(p1)];
        const Individual& b = population_[static_cast<std::size_t>(p2)];
        // The control treatment must not prefer the fitter parent either.
        child = by_fitness ? crossover(a.genome, score[static_cast<std::size_t>(p1)], b.genome, score[static_cast<std::size_t>(p2)])
                           : crossover(a.genome, 1.0, b.genome, 0.0);
        parents = {p1, p2};
      }
      mutate(child);
      next.push_back({std::move(child), 0.0, -1, {}, std::move(parents)});
    }
  }
  assert(static_cast<int>(next.size()) == options_.population_size);
  population_ = std::move(next);
  ++generation_;
  innovations_.new_generation();
}

void NeatEngine::seed_population(const Genome& genome) {
  const Genome& reference = population_.front().genome;
  if (genome.input_count != reference.input_count || genome.output_count != reference.output_count) {
    throw InputError("seed genome: " + std::to_string(genome.input_count) + " inputs and " +
                     std::to_string(genome.output_count) + " outputs, this engine's networks have " +
                     std::to_string(reference.input_count) + " and " + std::to_string(reference.output_count));
  }
  std::string why;
  if (!cppn::is_valid(genome, &why)) throw InputError("seed genome: " + why);
  int next_node = innovations_.next_node_id(), next_innovation = innovations_.next_innovation();
  for (const cppn::NodeGene& n : genome.nodes) next_node = std::max(next_node, n.id + 1);
  for (const ConnectionGene& c : genome.connections) next_innovation = std::max(next_innovation, c.innovation + 1);
  innovations_ = cppn::InnovationRecord(next_node, next_innovation);
  for (std::size_t k = 0; k < population_.size(); ++k) {
    population_[k] = Individual{genome, 0.0, -1, {}, {}};
    if (k > 0) mutate(population_[k].genome);
  }
  innovations_.new_generation();
}

nlohmann::json NeatEngine::checkpoint() const {
  nlohmann::json doc;
  std::ostringstream rng_state;
  rng_state << rng_;
  doc["rng"] = rng_state.str();
  doc["generation"] = generation_;
  doc["threshold"] = threshold_;
  doc["next_species_id"] = next_species_id_;
  doc["next_node_id"] = innovations_.next_node_id();
  doc["next_innovation"] = innovations_.next_innovation();
  doc["population"] = nlohmann::json::array();
  for (const Individual& individual : population_) {
    doc["population"].push_back({{"genome", cppn::to_json(individual.genome)}, {"fitness", individual.fitness}});
  }
  doc["species"] = nlohmann::json::array();
  for (const SpeciesRecord& s : species_) {
    doc["species"].push_back({{"id", s.id},
                              {"representative", cppn::to_json(s.representative)},
                              {"best_fitness", s.best_fitness},
                              {"last_improvement", s.last_improvement}});
  }
  return doc;
}

NeatEngine NeatEngine::restore(const nlohmann::json& doc, const NeatOptions& options, int inputs, int outputs,
                               const std::string& origin) {
  NeatEngine engine(options);
  const auto bad = [&](const std::string& field, const std::string& why) {
    return InputError(origin + ": field '" + field + "': " + why);
  };
  // Each genome must be one this run could have bred: the run's inputs and outputs, ids and
  // innovation numbers below the record's counters (new genes would collide otherwise).
  int max_node_id = inputs + outputs - 1, max_innovation = -1;
  const auto genome_at = [&](const nlohmann::json& item, const std::string& field) {
    cppn::Genome g = cppn::genome_from_json(item, origin + ": field '" + field + "'");
    if (g.input_count != inputs || g.output_count != outputs) {
      throw bad(field, "a genome with " + std::to_string(g.input_count) + " inputs and " + std::to_string(g.output_count) +
                           " outputs, but this run's CPPNs have " + std::to_string(inputs) + " and " + std::to_string(outputs) +
                           " (the run's config.json 'inputs' and decoder)");
    }
    max_node_id = std::max(max_node_id, g.nodes.empty() ? 0 : g.nodes.back().id);
    for (const cppn::ConnectionGene& c : g.connections) max_innovation = std::max(max_innovation, c.innovation);
    return g;
  };
  try {
    if (!doc.is_object()) throw bad("/engine", "must be an object");
    std::istringstream rng_state(doc.at("rng").get<std::string>());
    rng_state >> engine.rng_;
    if (!rng_state) throw bad("/engine/rng", "not a generator state");
    engine.generation_ = json_int(doc.at("generation"), origin + ": field '/engine/generation'", 0, core::kMaxGenerations);
    engine.threshold_ = json_number(doc.at("threshold"), origin + ": field '/engine/threshold'", 0.0,
                                    std::numeric_limits<double>::max());
    engine.next_species_id_ =
        json_int(doc.at("next_species_id"), origin + ": field '/engine/next_species_id'", 0, std::numeric_limits<int>::max());
    const int next_node_id =
        json_int(doc.at("next_node_id"), origin + ": field '/engine/next_node_id'", 0, std::numeric_limits<int>::max());
    const int next_innovation =
        json_int(doc.at("next_innovation"), origin + ": field '/engine/next_innovation'", 0, std::numeric_limits<int>::max());
    const auto& population = doc.at("population");
    if (!population.is_array()) throw bad("/engine/population", "must be an array");
    if (population.size() != static_cast<std::size_t>(options.population_size)) {
      throw bad("/engine/population", "holds " + std::to_string(population.size()) + " genomes but the population size is " +
                                          std::to_string(options.population_size));
    }
    for (std::size_t k = 0; k < population.size(); ++k) {
      const std::string field = "/engine/population/" + std::to_string(k);
      engine.population_.push_back({genome_at(population[k].at("genome"), field + "/genome"),
                                    json_number(population[k].at("fitness"), origin + ": field '" + field + "/fitness'", 0.0,
                                                std::numeric_limits<double>::max()),
                                    -1});
    }
    const auto& species = doc.at("species");
    if (!species.is_array()) throw bad("/engine/species", "must be an array");
    std::set<int> species_ids;
    for (std::size_t k = 0; k < species.size(); ++k) {
      const std::string field = "/engine/species/" + std::to_string(k);
      const auto& item = species[k];
      SpeciesRecord record{json_int(item.at("id"), origin + ": field '" + field + "/id'", 0, std::numeric_limits<int>::max()),
                           genome_at(item.at("representative"), field + "/representative"), 0,
                           json_number(item.at("best_fitness"), origin + ": field '" + field + "/best_fitness'", 0.0,
                                       std::numeric_limits<double>::max()),
                           json_int(item.at("last_improvement"), origin + ": field '" + field + "/last_improvement'", 0,
                                    engine.generation_)};
      if (!species_ids.insert(record.id).second) throw bad(field + "/id", "species id " + std::to_string(record.id) + " appears twice");
      if (record.id >= engine.next_species_id_) {
        throw bad(field + "/id", "species id " + std::to_string(record.id) + " is not below next_species_id = " +
                                     std::to_string(engine.next_species_id_));
      }
      engine.species_.push_back(std::move(record));
    }
    if (next_node_id <= max_node_id) {
      throw bad("/engine/next_node_id", std::to_string(next_node_id) + " but a genome uses node id " + std::to_string(max_node_id));
    }
    if (next_innovation <= max_innovation) {
      throw bad("/engine/next_innovation",
                std::to_string(next_innovation) + " but a genome uses innovation " + std::to_string(max_innovation));
    }
    engine.innovations_ = cppn::InnovationRecord(next_node_id, next_innovation);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(origin + ": corrupt checkpoint: " + describe_json_error(e));
  }
  return engine;
}

}  // namespace evovox::engines
