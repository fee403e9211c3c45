// The NEAT engine, operator by operator, and its determinism and checkpoints.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "evovox/cppn/network.h"
#include "evovox/materials/input_error.h"
#include "evovox/engines/neat.h"

namespace evovox::engines {
namespace {

using cppn::Genome;

NeatEngine make_engine(std::uint64_t seed = 7, int population = 30, SelectionMode selection = SelectionMode::kFitness) {
  NeatOptions options;
  options.population_size = population;
  options.selection = selection;
  return NeatEngine(options, 4, 1, seed);
}

bool acyclic(const Genome& g) {
  for (const auto& c : g.connections) {
    Genome without = g;
    std::erase_if(without.connections, [&](const cppn::ConnectionGene& x) { return x.innovation == c.innovation; });
    if (without.reaches(c.to, c.from)) return false;
  }
  return true;
}

TEST(Neat, InitialPopulationIsFullyConnected) {
  NeatEngine engine = make_engine();
  ASSERT_EQ(engine.population().size(), 30u);
  for (const Individual& i : engine.population()) {
    EXPECT_EQ(i.genome.connections.size(), 4u);
    for (const auto& c : i.genome.connections) {
      EXPECT_GE(c.weight, -1.0);
      EXPECT_LE(c.weight, 1.0);
    }
  }
  // Same structure, same innovation numbers in every genome.
  EXPECT_EQ(engine.population()[0].genome.connections[2].innovation, engine.population()[5].genome.connections[2].innovation);
}

TEST(Neat, CompatibilityCountsExcessDisjointAndWeights) {
  NeatEngine engine = make_engine();
  const Genome a = engine.population()[0].genome;
  EXPECT_DOUBLE_EQ(engine.compatibility(a, a), 0.0);
  Genome b = a;
  b.connections[0].weight += 1.0;  // mean weight difference 1/4
  EXPECT_NEAR(engine.compatibility(a, b), 0.25, 1e-12);
  Genome c = a;
  ASSERT_TRUE(engine.mutate_add_node(c));  // two excess genes (new innovations), same 4 matching
  EXPECT_NEAR(engine.compatibility(a, c), 2.0 * 2.0, 1e-12);
  Genome d = a;
  d.connections.erase(d.connections.begin());  // one disjoint gene (innovation 0)
  EXPECT_NEAR(engine.compatibility(a, d), 2.0, 1e-12);
}

TEST(Neat, CrossoverOfIdenticalParentsReturnsTheParent) {
  NeatEngine engine = make_engine();
  Genome parent = engine.population()[3].genome;
  for (int k = 0; k < 5; ++k) {
    engine.mutate_add_node(parent);
    engine.mutate_add_connection(parent);
  }
  for (int trial = 0; trial < 20; ++trial) EXPECT_EQ(engine.crossover(parent, 1.0, parent, 1.0), parent);
}

TEST(Neat, CrossoverTakesDisjointAndExcessGenesFromTheFitter) {
  NeatEngine engine = make_engine();
  Genome fit = engine.population()[0].genome;
  Genome weak = fit;
  ASSERT_TRUE(engine.mutate_add_node(fit));
  ASSERT_TRUE(engine.mutate_add_node(weak));
  const Genome child = engine.crossover(weak, 0.1, fit, 2.0);
  EXPECT_EQ(child.connections.size(), fit.connections.size());
  for (std::size_t k = 0; k < child.connections.size(); ++k) {
    EXPECT_EQ(child.connections[k].innovation, fit.connections[k].innovation);
  }
  EXPECT_EQ(child.hidden_count(), fit.hidden_count());
}

TEST(Neat, AddNodeSplitsAConnection) {
  NeatEngine engine = make_engine();
  Genome g = engine.population()[0].genome;
  const std::size_t before = g.connections.size();
  ASSERT_TRUE(engine.mutate_add_node(g));
  EXPECT_EQ(g.connections.size(), before + 2);
  EXPECT_EQ(g.hidden_count(), 1);
  EXPECT_EQ(g.enabled_connection_count(), static_cast<int>(before) + 1);
  const auto disabled = std::find_if(g.connections.begin(), g.connections.end(), [](const auto& c) { return !c.enabled; });
  ASSERT_NE(disabled, g.connections.end());
  const int hidden = g.nodes.back().id;
  const auto in = std::find_if(g.connections.begin(), g.connections.end(), [&](const auto& c) { return c.to == hidden; });
  const auto out = std::find_if(g.connections.begin(), g.connections.end(), [&](const auto& c) { return c.from == hidden; });
  EXPECT_EQ(in->from, disabled->from);
  EXPECT_DOUBLE_EQ(in->weight, 1.0);
  EXPECT_EQ(out->to, disabled->to);
  EXPECT_DOUBLE_EQ(out->weight, disabled->weight);
  // The same split in another genome of this generation gets the same numbers.
  Genome h = engine.population()[1].genome;
  for (int attempt = 0; attempt < 50 && h.hidden_count() == 0; ++attempt) {
    Genome trial = h;
    engine.mutate_add_node(trial);
    const auto split = std::find_if(trial.connections.begin(), trial.connections.end(), [](const auto& c) { return !c.enabled; });
    if (split != trial.connections.end() && split->innovation == disabled->innovation) h = trial;
  }
  ASSERT_EQ(h.hidden_count(), 1);
  EXPECT_EQ(h.nodes.back().id, hidden);
}

TEST(Neat, AddAndRemoveConnectionKeepNetworksFeedForward) {
  NeatEngine engine = make_engine();
  Genome g = engine.population()[0].genome;
  for (int k = 0; k < 200; ++k) {
    if (k % 3 == 0) engine.mutate_add_node(g);
    engine.mutate_add_connection(g);
    if (k % 7 == 0) engine.mutate_remove_connection(g);
    ASSERT_TRUE(acyclic(g)) << "after mutation " << k;
  }
  const cppn::CompiledNetwork network(g);  // compiles: a topological order exists
  EXPECT_EQ(network.output_count(), 1);
  const std::size_t before = g.connections.size();
  ASSERT_TRUE(engine.mutate_remove_connection(g));
  EXPECT_EQ(g.connections.size(), before - 1);
}

TEST(Neat, WeightMutationStaysWithinTheLimit) {
  NeatEngine engine = make_engine();
  Genome g = engine.population()[0].genome;
  const Genome original = g;
  for (int k = 0; k < 500; ++k) engine.mutate_weights(g);
  bool changed = false;
  for (std::size_t c = 0; c < g.connections.size(); ++c) {
    EXPECT_LE(std::abs(g.connections[c].weight), 3.0);
    changed = changed || g.connections[c].weight != original.connections[c].weight;
  }
  EXPECT_TRUE(changed);
}

TEST(Neat, ActivationMutationDrawsFromTheConfiguredSet) {
  NeatOptions options;
  options.activations = {cppn::Activation::kSine};
  NeatEngine engine(options, 3, 1, 1);
  Genome g = engine.population()[0].genome;
  ASSERT_TRUE(engine.mutate_activation(g));
  EXPECT_EQ(g.nodes.back().activation, cppn::Activation::kSine);  // the output node
}

TEST(Neat, ClonesFormOneSpecies) {
  NeatEngine engine = make_engine();
  const Genome clone = engine.population()[0].genome;
  for (Individual& i : engine.population()) i.genome = clone;
  engine.speciate();
  EXPECT_EQ(engine.species().size(), 1u);
}

TEST(ParetoNeat, FrontsOfKnownPoints) {
  // (behaviour, size): (3, 1) and (1, 3) are not dominated; (2, 1) is dominated by (3, 1) only;
  // (1, 1) by all the others; equal points share a front.
  const std::vector<int> fronts = pareto_fronts({{3, 1}, {1, 3}, {2, 1}, {1, 1}, {3, 1}});
  EXPECT_EQ(fronts, (std::vector<int>{0, 0, 1, 2, 0}));
  EXPECT_TRUE(pareto_fronts({}).empty());
  EXPECT_EQ(pareto_fronts({{5}}), std::vector<int>{0});
}

TEST(ParetoNeat, WithinASpeciesTheFrontComesFirstThenTheBehaviour) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    NeatOptions options;
    options.population_size = 12;
    options.selection = SelectionMode::kPareto;
    NeatEngine engine(options, 3, 1, seed);
    const Genome clone = engine.population()[0].genome;
    std::mt19937 rng(seed);
    for (Individual& i : engine.population()) {
      i.genome = clone;  // one species
      i.fitness = static_cast<double>(rng() % 5);
      i.objectives = {static_cast<double>(rng() % 5)};
    }
    engine.speciate();
    ASSERT_EQ(engine.species().size(), 1u);
    const std::vector<double> score = engine.selection_scores();
    std::vector<std::vector<double>> points;
    for (const Individual& i : engine.population()) points.push_back({i.fitness, i.objectives[0]});
    const std::vector<int> front = pareto_fronts(points);
    for (std::size_t a = 0; a < score.size(); ++a)
      for (std::size_t b = 0; b < score.size(); ++b) {
        const auto& ia = engine.population()[a];
        const auto& ib = engine.population()[b];
        const bool a_first = front[a] < front[b] || (front[a] == front[b] && ia.fitness > ib.fitness);
        if (a_first) {
          EXPECT_GT(score[a], score[b]) << "seed " << seed << ": " << a << " before " << b;
        }
      }
    // Plain NEAT ranks by fitness alone.
    NeatOptions plain = options;
    plain.selection = SelectionMode::kFitness;
    NeatEngine fitness_only(plain, 3, 1, seed);
    fitness_only.population() = engine.population();
    fitness_only.speciate();
    const std::vector<double> by_fitness = fitness_only.selection_scores();
    for (std::size_t k = 0; k < by_fitness.size(); ++k) EXPECT_EQ(by_fitness[k], engine.population()[k].fitness);
  }
}

TEST(ParetoNeat, SelectsForTheSecondObjectiveWhereTheBehaviourTies) {
  // Every genome scores the same behaviour; the second objective is the weight on connection 0.
  // Plain NEAT drifts; Pareto NEAT, ordering ties by the second objective's fronts, raises it.
  const auto run = [](SelectionMode mode) {
    NeatOptions options;
    options.selection = mode;
    NeatEngine engine(options, 3, 1, 7);
    double last = 0.0;
    for (int generation = 0; generation < 40; ++generation) {
      last = 0.0;
      for (Individual& i : engine.population()) {
        i.fitness = 1.0;
        const double w = i.genome.connections.empty() ? 0.0 : i.genome.connections.front().weight;
        i.objectives = {w};
        last += w / static_cast<double>(engine.population().size());
      }
      engine.evolve();
    }
    return last;
  };
  const double pareto = run(SelectionMode::kPareto), plain = run(SelectionMode::kFitness);
  EXPECT_GT(pareto, plain + 0.5) << "mean weight: Pareto " << pareto << ", plain " << plain;
  RecordProperty("mean_weight_pareto", std::to_string(pareto));
  RecordProperty("mean_weight_plain", std::to_string(plain));
}

// A fitness with a known optimum: the fraction of weight mass on connection 0, positive.
double toy_fitness(const Genome& g) {
  double sum = 0.0;
  for (const auto& c : g.connections) sum += std::abs(c.weight);
  return g.connections.empty() || sum == 0 ? 0.0 : std::max(0.0, g.connections.front().weight) / sum;
}

double run_toy(NeatEngine& engine, int generations) {
  double best = 0.0;
  for (int gen = 0; gen < generations; ++gen) {
    for (Individual& i : engine.population()) {
      i.fitness = toy_fitness(i.genome);
      best = std::max(best, i.fitness);
    }
    engine.evolve();
  }
  return best;
}

TEST(Neat, SameSeedSameEvolutionAndSelectionBeatsRandomParents) {
  NeatEngine a = make_engine(11), b = make_engine(11);
  const double best_a = run_toy(a, 40);
  const double best_b = run_toy(b, 40);
  EXPECT_EQ(best_a, best_b);
  ASSERT_EQ(a.population().size(), b.population().size());
  for (std::size_t k = 0; k < a.population().size(); ++k) EXPECT_EQ(a.population()[k].genome, b.population()[k].genome);
  NeatEngine control = make_engine(11, 30, SelectionMode::kRandom);
  // Mean over the final population: selection concentrates it near the optimum, drift does not.
  auto mean = [](const NeatEngine& e) {
    double s = 0;
    for (const Individual& i : e.population()) s += toy_fitness(i.genome);
    return s / static_cast<double>(e.population().size());
  };
  run_toy(control, 40);
  EXPECT_GT(mean(a), mean(control) + 0.1);
}

TEST(Neat, CheckpointRestoresTheExactState) {
  NeatEngine engine = make_engine(5);
  run_toy(engine, 10);
  NeatOptions options;
  NeatEngine copy = NeatEngine::restore(engine.checkpoint(), options, 4, 1, "test");
  run_toy(engine, 10);
  run_toy(copy, 10);
  for (std::size_t k = 0; k < engine.population().size(); ++k) EXPECT_EQ(copy.population()[k].genome, engine.population()[k].genome);
  EXPECT_EQ(copy.generation(), engine.generation());
  nlohmann::json corrupt = engine.checkpoint();
  corrupt.erase("rng");
  EXPECT_THROW(NeatEngine::restore(corrupt, options, 4, 1, "corrupt"), InputError);
  // A checkpoint of another run's CPPN shape (inputs or outputs) is refused, not decoded.
  EXPECT_THROW(NeatEngine::restore(engine.checkpoint(), options, 5, 1, "other inputs"), InputError);
  EXPECT_THROW(NeatEngine::restore(engine.checkpoint(), options, 4, 2, "other outputs"), InputError);
}

// NEAT's survival threshold: with survival_fraction f only the best ceil(f n) of a species may
// be parents. One species of clones (so the species is the population), fitness = index.
class SurvivalFraction : public ::testing::TestWithParam<double> {};

TEST_P(SurvivalFraction, OnlyTheBestOfASpeciesBecomeParents) {
  const double fraction = GetParam();
  NeatOptions options;
  options.population_size = 60;
  options.survival_fraction = fraction;
  NeatEngine engine(options, 4, 1, 3);
  const Genome clone = engine.population()[0].genome;
  for (std::size_t k = 0; k < engine.population().size(); ++k) {
    engine.population()[k].genome = clone;
    engine.population()[k].fitness = static_cast<double>(k);
  }
  engine.evolve();
  ASSERT_EQ(engine.species().size(), 1u);
  const int survivors = static_cast<int>(std::ceil(fraction * 60));
  int lowest_parent = 60;
  for (const Individual& child : engine.population()) {
    for (int parent : child.parents) lowest_parent = std::min(lowest_parent, parent);
  }
  EXPECT_GE(lowest_parent, 60 - survivors);
  // With every member allowed, tournaments of two do pick from the lower part (else the test
  // would not tell the two apart).
  if (fraction == 1.0) {
    EXPECT_LT(lowest_parent, 30);
  }
}

INSTANTIATE_TEST_SUITE_P(Fractions, SurvivalFraction, ::testing::Values(0.01, 0.2, 0.5, 1.0));

TEST(Neat, InvalidOptionsAreRefused) {
  NeatOptions options;
  options.add_node_probability = 1.5;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_THROW(NeatEngine(options, 3, 1, 1), InputError);
  for (double bad : {0.0, -0.1, 1.5}) {
    NeatOptions o;
    o.survival_fraction = bad;
    EXPECT_FALSE(o.IsValid(&error));
    EXPECT_NE(error.find("survival_fraction"), std::string::npos);
  }
}

}  // namespace
}  // namespace evovox::engines
