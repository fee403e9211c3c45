// The resonance-tuning task: weights, fitness, target profiles and files, evaluation, and a
// short CPPN-NEAT run that is independent of the thread count.

#include <gtest/gtest.h>

#include <random>

#include <filesystem>
#include <fstream>

#include "evovox/materials/input_error.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/engines/direct_evolution.h"
#include "evovox/resonance/resonance_task.h"

namespace evovox::resonance {
namespace {

using core::Evaluation;

ResonanceSetup small_setup(std::vector<double> targets = {}) {
  ResonanceSetup s;
  s.envelope = VoxelLayout({12, 3, 1}, 1e-3, MaterialIndex{1});
  s.library = MaterialLibrary::builtin("paper-two");
  s.modal.mode_count = 4;
  s.targets_hz = targets.empty() ? std::vector<double>(4, 1.0) : targets;
  return s;
}

TEST(Resonance, WeightsAndFitnessFollowSection733) {
  const auto linear = mode_weights(ErrorWeighting::kLinear, 10);
  EXPECT_DOUBLE_EQ(linear[0], 1.0);
  EXPECT_DOUBLE_EQ(linear[5], 0.5);
  EXPECT_DOUBLE_EQ(linear[9], 0.1);
  EXPECT_DOUBLE_EQ(mode_weights(ErrorWeighting::kQuadratic, 10)[5], 0.25);
  EXPECT_DOUBLE_EQ(mode_weights(ErrorWeighting::kFirstMode, 3)[1], 0.0);
  EXPECT_DOUBLE_EQ(mode_weights(ErrorWeighting::kUniform, 3)[2], 1.0);
  EXPECT_DOUBLE_EQ(resonance_fitness({0.1, -0.2}, {1.0, 0.5}), 1.0 / (0.01 + 0.5 * 0.04));
  EXPECT_DOUBLE_EQ(resonance_fitness({0.0, 0.0}, {1.0, 0.5}), 1e30);
  EXPECT_THROW(parse_weighting("cubic", "--weights"), InputError);
}

TEST(Resonance, GeneratedProfileLiesInTheMiddleHalfAndIsSorted) {
  const FrequencyBounds bounds = frequency_bounds(small_setup());
  ASSERT_EQ(bounds.soft_hz.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(bounds.stiff_hz[i] / bounds.soft_hz[i], std::sqrt(10.0), 1e-8);
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto profile = generate_profile(bounds, seed);
    EXPECT_TRUE(std::is_sorted(profile.begin(), profile.end()));
    // Before sorting each target lies within its own mode's middle 50 %; after sorting each
    // still lies within the overall span.
    for (double f : profile) {
      EXPECT_GE(f, bounds.soft_hz.front());
      EXPECT_LE(f, bounds.stiff_hz.back());
    }
  }
  EXPECT_EQ(generate_profile(bounds, 9), generate_profile(bounds, 9));
  EXPECT_NE(generate_profile(bounds, 9), generate_profile(bounds, 10));
  // The first target is drawn from mode 1's middle half unless sorting moved a lower one there.
  const auto p = generate_profile(bounds, 4);
  const double mid = 0.5 * (bounds.soft_hz[0] + bounds.stiff_hz[0]);
  const double half = 0.25 * (bounds.stiff_hz[0] - bounds.soft_hz[0]);
  EXPECT_LE(p[0], mid + half);
}

TEST(Resonance, TargetFilesAndTheirErrors) {
  const auto dir = std::filesystem::temp_directory_path() / "evovox_targets";
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  EXPECT_EQ(load_targets(write("a.csv", "# Hz\n100, 200\n300\n")), (std::vector<double>{100, 200, 300}));
  EXPECT_EQ(load_targets(write("b.json", "[1.5, 2.5]")), (std::vector<double>{1.5, 2.5}));
  EXPECT_EQ(load_targets(write("c.json", "{\"targets_hz\": [4, 5]}")), (std::vector<double>{4, 5}));
  auto message = [&](const std::filesystem::path& p) {
    try {
      load_targets(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(write("unsorted.csv", "300 200")).find("ascending"), std::string::npos);
  EXPECT_NE(message(write("negative.csv", "-5 200")).find("> 0"), std::string::npos);
  EXPECT_NE(message(write("text.csv", "100 abc")).find("'abc' is not a number"), std::string::npos);
  EXPECT_NE(message(write("empty.csv", "# nothing\n")).find("no target"), std::string::npos);
  try {
    validate_targets({100, 200}, 3, "few.csv");
    ADD_FAILURE() << "too few targets accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 target frequencies given, 3 modes requested"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(Resonance, EvaluatorScoresTheUniformLayoutAgainstItsOwnFrequencies) {
  const FrequencyBounds bounds = frequency_bounds(small_setup());
  ResonanceTask task(small_setup(bounds.stiff_hz));
  auto evaluator = task.make_evaluator();
  VoxelLayout stiff({12, 3, 1}, 1e-3, MaterialIndex{2});
  const Evaluation exact = evaluator->evaluate(stiff);
  ASSERT_TRUE(exact.valid) << exact.status;
  for (double e : exact.objectives) EXPECT_LT(std::abs(e), 1e-9);
  EXPECT_GT(exact.fitness, 1e15);
  const Evaluation soft = evaluator->evaluate(VoxelLayout({12, 3, 1}, 1e-3, MaterialIndex{1}));
  for (double e : soft.objectives) EXPECT_NEAR(e, 1.0 / std::sqrt(10.0) - 1.0, 1e-8);
  const auto warnings = reachability_warnings({bounds.soft_hz[0] * 0.5, bounds.soft_hz[1] * 1.1}, bounds);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("target 1"), std::string::npos);
  VoxelLayout holey = stiff;
  holey.set(3, 1, 0, kEmptyVoxel);
  EXPECT_FALSE(evaluator->evaluate(holey).valid);
  EXPECT_THROW(ResonanceTask(small_setup({300, 200, 100, 50})), InputError);
}

TEST(FrequencyObjective, GradientThroughSensitivitiesMatchesFiniteDifferences) {
  // S(x) of a random blend against a generated profile, linear weights: dS/dx_v from the
  // eigenvalue sensitivities against Richardson-extrapolated central differences of S.
  const ResonanceSetup setup = small_setup();
  const FrequencyBounds bounds = frequency_bounds(setup);
  const std::vector<double> targets = generate_profile(bounds, 4);
  const FrequencyObjective objective(targets, mode_weights(ErrorWeighting::kLinear, 4));
  fem::ModalOptions options;
  options.mode_count = 4;
  fem::ModalModel model(setup.envelope, setup.library, setup.mesh, setup.conditions, options);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  fem::MaterialBlend blend = fem::MaterialBlend::uniform(setup.envelope.size(), 1, 2, 0.5);
  for (double& x : blend.fraction) x = u(rng);
  const fem::ModalResult base = model.solve(blend);
  ASSERT_TRUE(base.ok());
  const Eigen::VectorXd gradient = objective.gradient(base.frequencies_hz, model.eigenvalue_sensitivities(blend, base));
  const auto s_at = [&](std::size_t v, double dx) {
    fem::MaterialBlend moved = blend;
    moved.fraction[v] += dx;
    const fem::ModalResult r = model.solve(moved);
    EXPECT_TRUE(r.ok());
    return objective.weighted_squared_error(objective.relative_errors(r.frequencies_hz));
  };
  for (std::size_t v : {0u, 7u, 19u, 35u}) {
    const double h = 1e-2;
    const double coarse = (s_at(v, h) - s_at(v, -h)) / (2 * h);
    const double fine = (s_at(v, h / 2) - s_at(v, -h / 2)) / h;
    const double fd = (4 * fine - coarse) / 3;
    EXPECT_NEAR(gradient[static_cast<Eigen::Index>(v)], fd, 1e-6 * std::abs(fd) + 1e-12) << "voxel " << v;
  }
  // The evolutionary fitness is the same objective.
  const std::vector<double> errors = objective.relative_errors(base.frequencies_hz);
  EXPECT_EQ(objective.fitness(errors), resonance_fitness(errors, objective.weights()));
  EXPECT_THROW(FrequencyObjective({100.0, 200.0}, {1.0}), InputError);
  EXPECT_THROW(FrequencyObjective({100.0, -200.0}, {1.0, 1.0}), InputError);
}

TEST(Resonance, CppnEvolutionIsIndependentOfThreadCountAndImproves) {
  const FrequencyBounds bounds = frequency_bounds(small_setup());
  ResonanceTask task(small_setup(generate_profile(bounds, 3)));
  cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, task.setup().envelope};
  engines::NeatOptions neat;
  neat.population_size = 12;
  std::vector<std::vector<double>> best;
  for (int threads : {1, 2}) {
    core::EvaluationPool pool(task, threads);
    engines::CppnEvolution evolution(neat, cppn::chapter7_inputs(), decoder, {12, 3, 1}, 1e-3, pool, 42);
    for (int g = 0; g < 15; ++g) evolution.step();
    ASSERT_TRUE(evolution.best().has_value());
    std::vector<double> trace;
    for (const auto& s : evolution.history()) trace.push_back(s.best_ever_fitness);
    best.push_back(trace);
    EXPECT_GE(trace.back(), trace.front());
    EXPECT_TRUE(std::is_sorted(trace.begin(), trace.end()));
  }
  EXPECT_EQ(best[0], best[1]);
}

// For any seed: a run on 2 threads equals a run on 1 thread checkpointed after 4 generations
// and continued from the checkpoint on 3 threads (same history, same best genome).
class CppnRunSeeds : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(CppnRunSeeds, ThreadCountAndResumeNeverChangeTheRun) {
  const FrequencyBounds bounds = frequency_bounds(small_setup());
  ResonanceTask task(small_setup(generate_profile(bounds, 2)));
  const cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, task.setup().envelope};
  engines::NeatOptions neat;
  neat.population_size = 10;
  core::EvaluationPool two(task, 2), one(task, 1), three(task, 3);
  engines::CppnEvolution straight(neat, cppn::chapter7_inputs(), decoder, {12, 3, 1}, 1e-3, two, GetParam());
  engines::CppnEvolution first(neat, cppn::chapter7_inputs(), decoder, {12, 3, 1}, 1e-3, one, GetParam());
  for (int g = 0; g < 10; ++g) straight.step();
  for (int g = 0; g < 4; ++g) first.step();
  engines::CppnEvolution resumed(neat, cppn::chapter7_inputs(), decoder, {12, 3, 1}, 1e-3, three, GetParam() + 99);
  resumed.restore(first.checkpoint(), "checkpoint");
  for (int g = 4; g < 10; ++g) resumed.step();
  ASSERT_EQ(resumed.history().size(), straight.history().size());
  for (std::size_t g = 0; g < straight.history().size(); ++g) {
    EXPECT_EQ(resumed.history()[g].best_fitness, straight.history()[g].best_fitness) << g;
    EXPECT_EQ(resumed.history()[g].best_ever_objectives, straight.history()[g].best_ever_objectives) << g;
  }
  EXPECT_EQ(resumed.best()->genome, straight.best()->genome);
}

INSTANTIATE_TEST_SUITE_P(Seeds, CppnRunSeeds, ::testing::Values(1u, 7u, 42u, 1234u));

TEST(Resonance, DirectEncodingBaselineIsDeterministicAndResumesExactly) {
  const FrequencyBounds bounds = frequency_bounds(small_setup());
  ResonanceTask task(small_setup(generate_profile(bounds, 3)));
  cppn::DecoderSpec decoder{cppn::DecoderKind::kStiffOrSoft, {1, 2}, task.setup().envelope};
  engines::DirectOptions options;
  options.population_size = 10;
  core::EvaluationPool two_threads(task, 2), one_thread(task, 1), another(task, 1);
  engines::DirectEvolution straight(options, decoder, {12, 3, 1}, 1e-3, two_threads, 9);
  engines::DirectEvolution first_half(options, decoder, {12, 3, 1}, 1e-3, one_thread, 9);
  for (int g = 0; g < 12; ++g) straight.step();
  for (int g = 0; g < 5; ++g) first_half.step();
  engines::DirectEvolution resumed(options, decoder, {12, 3, 1}, 1e-3, another, 12345);  // seed replaced by the checkpoint
  resumed.restore(first_half.checkpoint(), "test");
  for (int g = 5; g < 12; ++g) resumed.step();
  EXPECT_EQ(resumed.population(), straight.population());
  ASSERT_TRUE(straight.best().has_value());
  EXPECT_EQ(resumed.best()->genome, straight.best()->genome);
  EXPECT_EQ(resumed.best()->phenotype.materials(), straight.best()->phenotype.materials());
  EXPECT_GE(straight.history().back().best_ever_fitness, straight.history().front().best_fitness);
  // One gene per voxel: 36 voxels x 1 output.
  EXPECT_EQ(straight.population().front().size(), 36u);
  nlohmann::json wrong = first_half.checkpoint();
  wrong["encoding"] = "cppn";
  EXPECT_THROW(resumed.restore(wrong, "wrong"), InputError);
}

}  // namespace
}  // namespace evovox::resonance
