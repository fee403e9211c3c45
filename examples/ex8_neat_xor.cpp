// Example 8: the NEAT engine on XOR, the benchmark of the NEAT paper.
//
// Stanley and Miikkulainen (2002, "Evolving neural networks through augmenting topologies",
// section 4) introduced NEAT with this problem: XOR is not linearly separable, so a network
// must grow at least one hidden node to solve it, and a NEAT that does not complexify, speciate
// or protect new structure fails or is slow. Their figures over 100 runs, population 150: a
// solution in 32 generations on average (4 755 networks evaluated), the worst run 90
// generations, no failure, 2.35 hidden nodes. docs/validation.md puts evovox's engine beside
// them and beside neat-python's XOR example run on the same machine.
//
// The engine is the one that evolves CPPNs for tuning and robots. Three settings:
//   paper        the paper's parameters mapped onto evovox's options (below); the default
//   paper-large  the same with the add-link rate the paper gives for larger populations, 0.3
//   evovox       evovox's own defaults (the seed's CPPN settings) at population 150
// Every setting makes the networks plain neural networks: hidden nodes sigmoid, no activation
// mutation. Inputs x1, x2 and a bias of 1; the output node's tanh read as p = (tanh + 1) / 2, a
// sigmoid of twice the node's sum.
//
// Sample runs:
//   build/examples/ex8_neat_xor                        # 20 runs (seeds 1-20), the paper's settings
//   build/examples/ex8_neat_xor 100 paper xor.csv      # 100 runs, one CSV row per run
//   build/examples/ex8_neat_xor 100 evovox             # the CPPN defaults on a neural network problem
// Exit code 0 when every run solves XOR within 300 generations and every solution, read again
// gene by gene, computes XOR with at least one hidden node.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "evovox/core/statistics.h"
#include "evovox/cppn/network.h"
#include "evovox/engines/neat.h"

namespace {

using namespace evovox;

// 1. The problem: the four cases, each with a bias input of 1.
const Eigen::ArrayXXd& xor_inputs() {
  static const Eigen::ArrayXXd inputs = [] {
    Eigen::ArrayXXd x(4, 3);
    x << 0, 0, 1, 0, 1, 1, 1, 0, 1, 1, 1, 1;
    return x;
  }();
  return inputs;
}
constexpr double kTargets[4] = {0.0, 1.0, 1.0, 0.0};

struct Answer {
  double fitness;  // the paper's (4 - sum of |error|)^2, 16 for a perfect network
  bool solved;     // every case on the right side of 0.5 (the paper's criterion)
};

// 2. One network on the four cases.
Answer score(const Eigen::ArrayXd& output) {
  double error = 0.0;
  bool solved = true;
  for (int k = 0; k < 4; ++k) {
    const double p = 0.5 * (output(k) + 1.0);
    error += std::abs(p - kTargets[k]);
    solved = solved && (p > 0.5) == (kTargets[k] > 0.5);
  }
  return {(4.0 - error) * (4.0 - error), solved};
}
Answer evaluate(const cppn::Genome& genome) { return score(cppn::CompiledNetwork(genome).evaluate(xor_inputs()).col(0)); }

// The same network read straight off the genome, node by node from the output back (no
// compilation, no ordering): the check that a solution is what the compiled network says.
double node_value(const cppn::Genome& genome, int id, const Eigen::ArrayXd& x, std::map<int, double>& memo) {
  if (id < genome.input_count) return x(id);
  if (const auto it = memo.find(id); it != memo.end()) return it->second;
  double sum = 0.0;
  for (const cppn::ConnectionGene& c : genome.connections) {
    if (c.enabled && c.to == id) sum += c.weight * node_value(genome, c.from, x, memo);
  }
  const cppn::NodeGene* node = genome.find_node(id);
  double value = cppn::apply(node->activation, sum);
  if (node->kind == cppn::NodeKind::kOutput) value = std::tanh(value);
  return memo[id] = value;
}
Answer evaluate_from_genes(const cppn::Genome& genome) {
  Eigen::ArrayXd output(4);
  for (int k = 0; k < 4; ++k) {
    std::map<int, double> memo;
    output(k) = node_value(genome, genome.input_count, xor_inputs().row(k).transpose(), memo);
  }
  return score(output);
}

struct RunResult {
  int generation = -1;  // of the first solution (0 = the initial population); -1: none
  long evaluations = 0;  // networks evaluated up to and including that generation
  int hidden_nodes = 0;
  int enabled_connections = 0;
  bool checked = false;  // the solution computes XOR and has a hidden node
};

// 3. The settings. The paper (section 4.1): compatibility c1 = c2 = 1, c3 = 0.4, threshold 3
//    (fixed), a species that has not improved in 15 generations does not reproduce, the champion
//    of a species of more than five is copied, 80 % of genomes get their weights mutated (each
//    weight perturbed, 10 % of them replaced), 25 % of offspring without crossover, add-node 0.03,
//    add-link 0.05 (0.3 for larger populations), no connection removal. Its sigmoid is
//    1 / (1 + exp(-4.9 x)), 4.9 times steeper than evovox's, so its weights are evovox's divided
//    by 4.9: c3 is 0.4 / 4.9 here, and NEAT's reference release caps weights at +-8 and perturbs
//    them by up to +-2.5, which are +-39.2 and +-12.25 here. Parents are drawn uniformly from the best 20 % of their species (the
//    reference release's survival threshold). Not mapped: interspecies mating (0.001).
std::optional<engines::NeatOptions> settings(const char* name) {
  engines::NeatOptions options;
  options.population_size = 150;
  options.activations = {cppn::Activation::kSigmoid};
  options.change_activation_probability = 0.0;
  if (std::strcmp(name, "evovox") == 0) return options;
  if (std::strcmp(name, "paper") != 0 && std::strcmp(name, "paper-large") != 0) return std::nullopt;
  constexpr double kSteepness = 4.9;
  options.excess_coefficient = 1.0;
  options.disjoint_coefficient = 1.0;
  options.weight_coefficient = 0.4 / kSteepness;
  options.compatibility_threshold = 3.0;
  options.threshold_step = 0.0;
  options.species_dropoff_age = 15;
  options.stagnation_penalty = 0.0;
  options.elitism_min_species_size = 6;
  options.weight_mutation_probability = 0.8;
  options.weight_mutation_per_link = 1.0;
  options.weight_replace_probability = 0.1;
  options.weight_limit = 8.0 * kSteepness;
  options.weight_perturbation_power = 2.5 * kSteepness;
  options.mutation_only_fraction = 0.25;
  options.add_node_probability = 0.03;
  options.add_connection_probability = std::strcmp(name, "paper-large") == 0 ? 0.3 : 0.05;
  options.remove_connection_probability = 0.0;
  options.survival_fraction = 0.2;
  options.tournament_size = 1;
  return options;
}

// 4. One run: evaluate, stop at the first generation holding a solution, else evolve.
RunResult run(const engines::NeatOptions& options, std::uint64_t seed, int max_generations) {
  engines::NeatEngine engine(options, 3, 1, seed);
  RunResult result;
  for (int g = 0; g < max_generations; ++g) {
    const cppn::Genome* solution = nullptr;
    for (engines::Individual& individual : engine.population()) {
      const Answer answer = evaluate(individual.genome);
      individual.fitness = answer.fitness;
      ++result.evaluations;
      if (answer.solved && solution == nullptr) solution = &individual.genome;
    }
    if (solution != nullptr) {
      result.generation = g;
      result.hidden_nodes = solution->hidden_count();
      result.enabled_connections = solution->enabled_connection_count();
      // A network without a hidden node is a weighted sum through one monotone function, which
      // cannot separate XOR: a "solution" without one would mean a broken evaluation.
      result.checked = evaluate_from_genes(*solution).solved && result.hidden_nodes > 0;
      return result;
    }
    engine.evolve();
  }
  return result;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 20;
  const char* name = argc > 2 ? argv[2] : "paper";
  const char* csv_path = argc > 3 ? argv[3] : nullptr;
  constexpr int kMaxGenerations = 300;
  const std::optional<engines::NeatOptions> options = settings(name);
  if (runs < 1 || !options) {
    std::fprintf(stderr, "usage: ex8_neat_xor [RUNS >= 1] [paper | paper-large | evovox] [CSV]\n");
    return 2;
  }

  // 5. The runs, seeds 1..runs.
  std::FILE* csv = csv_path ? std::fopen(csv_path, "w") : nullptr;
  if (csv_path && !csv) {
    std::fprintf(stderr, "ex8_neat_xor: cannot write %s\n", csv_path);
    return 2;
  }
  if (csv) std::fprintf(csv, "seed,generation,evaluations,hidden_nodes,enabled_connections\n");
  std::vector<double> generations, evaluations, hidden;
  int failures = 0, unchecked = 0;
  for (int seed = 1; seed <= runs; ++seed) {
    const RunResult r = run(*options, static_cast<std::uint64_t>(seed), kMaxGenerations);
    if (r.generation < 0) {
      ++failures;
      if (csv) std::fprintf(csv, "%d,,%ld,,\n", seed, r.evaluations);
      continue;
    }
    if (!r.checked) ++unchecked;
    generations.push_back(r.generation);
    evaluations.push_back(static_cast<double>(r.evaluations));
    hidden.push_back(r.hidden_nodes);
    if (csv) std::fprintf(csv, "%d,%d,%ld,%d,%d\n", seed, r.generation, r.evaluations, r.hidden_nodes, r.enabled_connections);
  }
  if (csv) std::fclose(csv);

  // 6. The figures the paper reports, beside its own.
  std::printf("settings %s, %d runs, population 150, at most %d generations: %d failed\n", name, runs, kMaxGenerations,
              failures);
  if (!generations.empty()) {
    std::printf("generations to a solution: mean %.1f, median %.1f, worst %.0f   (paper: mean 32, worst 90)\n", mean(generations),
                core::median(generations), *std::max_element(generations.begin(), generations.end()));
    std::printf("networks evaluated: mean %.0f, median %.0f                       (paper: mean 4755)\n", mean(evaluations),
                core::median(evaluations));
    std::printf("hidden nodes of the solutions: mean %.2f                          (paper: 2.35)\n", mean(hidden));
  }
  if (unchecked > 0) std::printf("%d solutions did not compute XOR again or had no hidden node\n", unchecked);
  return failures == 0 && unchecked == 0 ? 0 : 1;
}
