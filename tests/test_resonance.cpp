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
#include "evovox/resonance/calibration.h"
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
  // Tables with a header row, as a spreadsheet or an FFT tool writes them: the frequency column
  // by its name, rows ordered by a mode column when there is one.
  const std::vector<double> three{100, 200, 300};
  EXPECT_EQ(load_targets(write("column.csv", "frequency\n100\n200\n300\n")), three);
  EXPECT_EQ(load_targets(write("modes.csv", "mode,frequency_hz\n1,100\n2,200\n3,300\n")), three);
  EXPECT_EQ(load_targets(write("any-order.csv", "# peaks\nMode, amplitude, Hz\n3, 0.1, 300\n1, 0.7, 100\n2, 0.2, 200\n")),
            three);
  EXPECT_EQ(load_targets(write("no-mode.csv", "peak_freq amplitude\n100 5\n200 4\n300 3\n")), three);
  const std::vector<std::pair<std::string, std::string>> refused{
      {"mode,a,b\n1,2,3\n", "line 1: a table with columns mode, a, b: none of them names the frequency"},
      {"f_hz,freq\n1,2\n", "more than one of them names the frequency"},
      {"mode,hz\n1,100\n1,200\n", "column 'mode': mode 1 is given twice"},
      {"mode,hz\n1,100\n3,200\n", "line 3: column 'mode': 3 is not a mode number of this table (allowed: whole "
                                    "numbers 1..2, each once)"},
      {"mode,hz\n1.5,100\n", "1.5 is not a mode number"},
      {"mode,hz\n1,100\n2\n", "line 3: 1 fields, the header names 2"},
      {"mode,hz\n1,abc\n", "line 2: column 'hz': 'abc' is not a number"},
      {"mode,hz\n1,300\n2,200\n", "ascending"},
      // Without a header, mode numbers are read as frequencies: the message says how to name them.
      {"1,100\n2,200\n3,300\n", "if the file is a table, name its columns in a first line"},
  };
  for (const auto& [text, says] : refused) {
    EXPECT_NE(message(write("refused.csv", text)).find(says), std::string::npos) << text << message(write("refused.csv", text));
  }
  // Measurements may leave modes out (a test that did not show them): the mode numbers come
  // with the frequencies; targets may not.
  const NumberedFrequencies gaps = load_numbered_frequencies(write("gaps.csv", "mode,hz\n5,500\n1,100\n2,200\n"), "measured");
  EXPECT_EQ(gaps.modes, (std::vector<int>{1, 2, 5}));
  EXPECT_EQ(gaps.hz, (std::vector<double>{100, 200, 500}));
  EXPECT_EQ(load_numbered_frequencies(write("plain.csv", "100 200 300"), "measured").modes, (std::vector<int>{1, 2, 3}));
  EXPECT_NE(message(write("gaps.csv", "mode,hz\n5,500\n1,100\n")).find("5 is not a mode number of this table (allowed: "
                                                                       "whole numbers 1..2"),
            std::string::npos);
  const auto numbered_message = [&](const std::filesystem::path& p) {
    try {
      load_numbered_frequencies(p, "measured frequency");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(numbered_message(write("far.csv", "mode,hz\n1001,500\n")).find("1001 is not a mode number of this table "
                                                                          "(allowed: whole numbers 1..1000"),
            std::string::npos);
  EXPECT_NE(numbered_message(write("twice.csv", "mode,hz\n3,100\n3,200\n")).find("mode 3 is given twice"), std::string::npos);
  // modal-fit's table: frequency_hz is the frequency beside other columns that say Hz; its
  // peak numbers are not mode numbers, so a table with peaks and no modes is refused.
  const NumberedFrequencies fitted = load_numbered_frequencies(
      write("fitted.csv", "peak,mode,frequency_hz,frequency_se_hz,peak_hz\n1,1,100.5,0.1,100\n2,4,400.5,0.2,401\n"), "measured");
  EXPECT_EQ(fitted.modes, (std::vector<int>{1, 4}));
  EXPECT_EQ(fitted.hz, (std::vector<double>{100.5, 400.5}));
  EXPECT_NE(numbered_message(write("peaks.csv", "peak,frequency_hz\n1,100\n2,400\n")).find("line 1: column 'peak' numbers the peaks a test showed, not the model's modes"),
            std::string::npos);
  EXPECT_NE(numbered_message(write("order.csv", "mode,hz\n2,300\n4,200\n")).find("ascending"), std::string::npos);
  try {
    validate_targets({100, 200}, 3, "few.csv");
    ADD_FAILURE() << "too few targets accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 target frequencies given, 3 modes requested"), std::string::npos);
  }
  // Named values read as English in both messages ("frequencys" once did not).
  for (const auto& [values, expected] :
       {std::pair{std::vector<double>{100}, "1 measured frequencies given, 2 modes requested"},
        std::pair{std::vector<double>{200, 100}, "measured frequencies must be ascending"}}) {
    try {
      validate_targets(values, 2, "measured.csv", "measured frequency");
      ADD_FAILURE() << "bad measurements accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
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

TEST(Resonance, LimitsReportChecksEveryBandModeAndTheLimits) {
  // A 10x3 part, all soft, against bands placed on its own modes: one on mode 2, one on mode 7
  // (above the 4 targets, so checked only through band_modes), one clear between modes 3 and 4.
  ResonanceSetup s = small_setup();
  s.envelope = VoxelLayout({10, 3, 1}, 1e-3, MaterialIndex{1});
  s.modal.mode_count = 8;
  const FrequencyBounds all = frequency_bounds(s);
  s.modal.mode_count = 4;
  s.targets_hz.assign(all.stiff_hz.begin(), all.stiff_hz.begin() + 4);
  const std::vector<double>& f = all.soft_hz;
  s.bands = {{f[1] * 0.99, f[1] * 1.01}, {f[6] * 0.99, f[6] * 1.01}, {f[2] * 1.01, f[3] * 0.99}};
  s.band_modes = 8;
  // A mass limit equal to the all-soft part's mass, as a user writes it (30 voxels of 1e-6 kg):
  // met, though the voxels' masses sum to 3.0000000000000014e-5 kg.
  s.max_mass_kg = 3.0e-5;
  s.max_stiff_fraction = 0.0;
  const ResonanceTask task(s);
  const VoxelLayout soft({10, 3, 1}, 1e-3, MaterialIndex{1});
  EXPECT_TRUE(task.make_evaluator()->evaluate(soft).valid);
  const nlohmann::json r = task.limits_report(soft);
  EXPECT_EQ(r["modes_checked"], 8);
  EXPECT_EQ(r["stiff_fraction"].get<double>(), 0.0);
  EXPECT_TRUE(r["stiff_fraction_met"].get<bool>());
  EXPECT_GT(r["mass_kg"].get<double>(), 3.0e-5);  // the rounding the comparison allows
  EXPECT_TRUE(r["mass_met"].get<bool>());
  ASSERT_EQ(r["bands"].size(), 3u);
  ASSERT_EQ(r["bands"][0]["modes_inside"].size(), 1u);
  EXPECT_EQ(r["bands"][0]["modes_inside"][0]["mode"], 2);
  EXPECT_NEAR(r["bands"][0]["modes_inside"][0]["frequency_hz"].get<double>(), f[1], 1e-6 * f[1]);
  ASSERT_EQ(r["bands"][1]["modes_inside"].size(), 1u);
  EXPECT_EQ(r["bands"][1]["modes_inside"][0]["mode"], 7);  // beyond the targets' measurements
  EXPECT_TRUE(r["bands"][2]["modes_inside"].empty());
  const int nearest = r["bands"][2]["nearest_mode"];
  EXPECT_EQ(nearest, f[2] * 0.01 < f[3] * 0.01 ? 3 : 4);
  EXPECT_NEAR(r["bands"][2]["clearance_hz"].get<double>(), std::min(f[2] * 0.01, f[3] * 0.01), 1e-6 * f[3]);
  EXPECT_FALSE(r["met"].get<bool>());
  // The constraint the gradient methods see sums 1/n per stiff voxel, which rounds above k/n
  // (6 of 36: 0.16666666666666669 > 1/6): one comparison, core::exceeds_bound, holds a design
  // exactly at its limit and refuses one voxel more.
  {
    ResonanceSetup limited = small_setup(std::vector<double>(all.stiff_hz.begin(), all.stiff_hz.begin() + 4));
    limited.max_stiff_fraction = 6.0 / 36.0;
    const ResonanceTask sixth(limited);
    const core::LinearConstraint c = sixth.constraints().at(0);
    std::vector<double> x(36, 0.0);
    for (int v = 0; v < 6; ++v) x[static_cast<std::size_t>(v)] = 1.0;
    EXPECT_GT(c.value(x), c.bound);
    EXPECT_FALSE(core::exceeds_bound(c.value(x), c.bound));
    x[6] = 1.0;
    EXPECT_TRUE(core::exceeds_bound(c.value(x), c.bound));
  }
  // The stiff part breaks the stiff-fraction limit.
  const VoxelLayout stiff({10, 3, 1}, 1e-3, MaterialIndex{2});
  const nlohmann::json rs = task.limits_report(stiff);
  EXPECT_EQ(rs["stiff_fraction"].get<double>(), 1.0);
  EXPECT_FALSE(rs["stiff_fraction_met"].get<bool>());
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

// ---- Calibration from measured frequencies ------------------------------------------------

// A 16x4 two-material part whose "true" materials differ from the nominal library; its
// frequencies with a relative noise of `noise` are the measurements.
CalibrationSetup synthetic_part(const std::vector<Material>& truth, double noise, unsigned seed, int modes = 6) {
  CalibrationSetup s;
  s.library = MaterialLibrary::builtin("paper-two");
  std::mt19937 rng(seed);
  s.layout = VoxelLayout({16, 4, 1}, 1e-3, MaterialIndex{1});
  for (auto& m : s.layout.materials()) m = static_cast<MaterialIndex>(1 + rng() % 2);
  const MaterialLibrary true_library("truth", "", truth);
  fem::ModalOptions options;
  options.mode_count = modes;
  fem::ModalModel model(s.layout, true_library, s.mesh, s.conditions, options);
  const fem::ModalResult exact = model.solve(s.layout);
  EXPECT_TRUE(exact.ok());
  std::normal_distribution<double> gauss(0.0, noise);
  for (double f : exact.frequencies_hz) s.measured_hz.push_back(f * (1.0 + gauss(rng)));
  std::sort(s.measured_hz.begin(), s.measured_hz.end());
  return s;
}

std::vector<Material> perturbed(double soft_e, double stiff_e, double soft_nu = 0.3, double stiff_rho = 1000.0) {
  std::vector<Material> m = MaterialLibrary::builtin("paper-two").materials();
  m[0].youngs_modulus_pa *= soft_e;
  m[1].youngs_modulus_pa *= stiff_e;
  m[0].poisson_ratio = soft_nu;
  m[1].density_kg_per_m3 = stiff_rho;
  return m;
}

class CalibrationNoise : public ::testing::TestWithParam<unsigned> {};

TEST_P(CalibrationNoise, RecoversYoungsModuliWithinOnePercentFromNoisyFrequencies) {
  const std::vector<Material> truth = perturbed(1.12, 0.93);
  const CalibrationSetup setup = synthetic_part(truth, 1e-3, GetParam(), 10);
  const CalibrationResult r = calibrate(setup, CalibrationOptions{});
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  ASSERT_EQ(r.parameters.size(), 2u);
  for (const FittedParameter& p : r.parameters) {
    const double exact = truth[p.material - 1].youngs_modulus_pa;
    EXPECT_NEAR(p.estimate / exact, 1.0, 0.01) << p.material_name;
    ASSERT_TRUE(p.standard_error.has_value());
    EXPECT_GT(*p.standard_error, 0.0);
    EXPECT_LT(std::abs(p.estimate - exact), 5.0 * *p.standard_error + 1e-3 * exact) << p.material_name;
  }
  EXPECT_LT(r.rms_relative_residual, 3e-3);
  EXPECT_EQ(r.calibrated.at(1).youngs_modulus_pa, r.parameters[0].estimate);
}

INSTANTIATE_TEST_SUITE_P(Seeds, CalibrationNoise, ::testing::Values(1u, 2u, 3u, 4u));

TEST(Calibration, AnalyticJacobianMatchesFiniteDifferences) {
  // E, density (with the mass) and Poisson ratio: every kind of derivative, in plane stress,
  // plane strain and 3-D.
  const std::vector<Material> truth = perturbed(1.05, 0.97, 0.33, 1080.0);
  for (int variant = 0; variant < 3; ++variant) {
    CalibrationSetup setup = synthetic_part(truth, 0.0, 9, 8);
    if (variant == 1) setup.mesh.plane_model = fem::PlaneModel::kPlaneStrain;
    if (variant == 2) {
      setup.layout = VoxelLayout({8, 2, 2}, 1e-3, MaterialIndex{1});
      for (std::size_t g = 0; g < setup.layout.materials().size(); g += 3) setup.layout.materials()[g] = 2;
    }
    setup.measured_mass_kg = 1e-6;
    CalibrationOptions options;
    options.fields = {MaterialField::kYoungsModulus, MaterialField::kDensity, MaterialField::kPoissonRatio};
    std::vector<double> p{std::log(1.1e9), std::log(950.0), 0.28, std::log(9e9), std::log(1020.0), 0.36};
    const CalibrationResiduals at = calibration_residuals(setup, options, p);
    ASSERT_TRUE(at.ok);
    const std::size_t rows = at.residuals.size();
    ASSERT_EQ(rows, 9u);
    for (std::size_t k = 0; k < p.size(); ++k) {
      auto residuals_at = [&](double step) {
        std::vector<double> q = p;
        q[k] += step;
        return calibration_residuals(setup, options, q).residuals;
      };
      const double h = 1e-3;
      const auto a = residuals_at(h), b = residuals_at(-h), c = residuals_at(h / 2), d = residuals_at(-h / 2);
      for (std::size_t i = 0; i < rows; ++i) {
        const double fd = (4.0 * (c[i] - d[i]) / h - (a[i] - b[i]) / (2 * h)) / 3.0;  // Richardson
        // The floor: rounding in the solved frequencies (about 1e-12) over the step.
        EXPECT_NEAR(at.jacobian[i * p.size() + k], fd, 1e-6 * std::abs(fd) + 3e-8)
            << "variant " << variant << " residual " << i << " parameter " << k;
      }
    }
  }
}

// The constants' residual (MeasuredModalConstants) obeys the scaling laws exactly, which its
// finite-difference Jacobian must reproduce: every E and density times c divides the model's
// constants by c (the mean log ratio rises by log c: the E and density columns sum to 1), and
// every E alone leaves the M-normalised shapes as they are (the E columns sum to 0).
TEST(Calibration, ModalConstantResidualFollowsTheScalingLaws) {
  const std::vector<Material> truth = perturbed(1.05, 0.97, 0.3, 1080.0);
  CalibrationSetup setup = synthetic_part(truth, 0.0, 9, 6);
  fem::ModalOptions modal;
  modal.mode_count = 6;
  fem::ModalModel model(setup.layout, MaterialLibrary("truth", "", truth), setup.mesh, setup.conditions, modal);
  const fem::ModalResult exact = model.solve(setup.layout);
  ASSERT_TRUE(exact.ok());
  resonance::MeasuredModalConstants constants;
  const std::size_t tip = fem::nearest_node(model.mesh(), {0.016, 0.004, 0.0}) * 2 + 1;
  constants.reference_dof = tip;
  for (int k = 4; k <= 16; k += 4) constants.point_dofs.push_back(fem::nearest_node(model.mesh(), {0.001 * k, 0.004, 0.0}) * 2 + 1);
  for (Eigen::Index r = 0; r < 6; ++r) {
    std::vector<std::complex<double>> row;
    for (const std::size_t dof : constants.point_dofs) row.emplace_back(exact.mode_shapes(static_cast<Eigen::Index>(dof), r) * exact.mode_shapes(static_cast<Eigen::Index>(tip), r));
    constants.constants.push_back(row);
  }
  setup.measured_constants = constants;
  CalibrationOptions options;
  options.fields = {MaterialField::kYoungsModulus, MaterialField::kDensity};
  const std::vector<double> p{std::log(1.1e9), std::log(950.0), std::log(9e9), std::log(1020.0)};
  const CalibrationResiduals at = calibration_residuals(setup, options, p);
  ASSERT_TRUE(at.ok);
  ASSERT_EQ(at.residuals.size(), 7u);  // six frequencies and the constants' scale
  const double* row = &at.jacobian[6 * p.size()];
  EXPECT_NEAR(row[0] + row[1] + row[2] + row[3], 1.0, 1e-6);
  EXPECT_NEAR(row[0] + row[2], 0.0, 1e-6);
  EXPECT_GT(std::abs(row[1] - row[3]), 1e-3);  // the two densities weigh differently
  // At the truth the measured constants are the model's: the residual is zero.
  const std::vector<double> true_p{std::log(truth[0].youngs_modulus_pa), std::log(truth[0].density_kg_per_m3),
                                   std::log(truth[1].youngs_modulus_pa), std::log(truth[1].density_kg_per_m3)};
  EXPECT_NEAR(calibration_residuals(setup, options, true_p).residuals[6], 0.0, 1e-9);
}

// A hammer or shaker test shows some modes only: measurements of modes 1, 2, 4, 6 and 9 (the
// others left out) name them, and the fit recovers the moduli from those alone, its residuals
// and model frequencies those of the named modes; its rows are those of the full problem's.
TEST(Calibration, FitsTheModesATestShowed) {
  const std::vector<Material> truth = perturbed(1.12, 0.93);
  const CalibrationSetup all = synthetic_part(truth, 0.0, 2, 10);
  CalibrationSetup some = all;
  some.measured_modes = {1, 2, 4, 6, 9};
  some.measured_hz.clear();
  for (const int mode : some.measured_modes) some.measured_hz.push_back(all.measured_hz[static_cast<std::size_t>(mode - 1)]);
  const CalibrationResult r = calibrate(some, CalibrationOptions{});
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  EXPECT_EQ(r.modes, some.measured_modes);
  ASSERT_EQ(r.model_hz.size(), 5u);
  for (const FittedParameter& p : r.parameters) {
    EXPECT_NEAR(p.estimate / truth[p.material - 1].youngs_modulus_pa, 1.0, 1e-6) << p.material_name;
  }
  for (std::size_t i = 0; i < r.model_hz.size(); ++i) EXPECT_NEAR(r.model_hz[i] / some.measured_hz[i], 1.0, 1e-7);
  // The same data read as modes 1..5 is another (wrong) problem: it does not fit.
  CalibrationSetup misread = some;
  misread.measured_modes.clear();
  const CalibrationResult wrong = calibrate(misread, CalibrationOptions{});
  EXPECT_GT(wrong.rms_relative_residual, 100.0 * r.rms_relative_residual + 1e-3);

  const std::vector<double> p{std::log(1.05e9), std::log(9.6e9)};
  const CalibrationResiduals at = calibration_residuals(some, CalibrationOptions{}, p);
  const CalibrationResiduals full = calibration_residuals(all, CalibrationOptions{}, p);
  ASSERT_TRUE(at.ok && full.ok);
  for (std::size_t i = 0; i < some.measured_modes.size(); ++i) {
    const auto row = static_cast<std::size_t>(some.measured_modes[i] - 1);
    // The two solve 9 and 10 modes: the same eigenpairs to the solver's tolerance.
    EXPECT_NEAR(at.residuals[i], full.residuals[row], 1e-9 * std::abs(full.residuals[row]));
    for (std::size_t k = 0; k < p.size(); ++k) {
      EXPECT_NEAR(at.jacobian[i * 2 + k], full.jacobian[row * 2 + k], 1e-9 * std::abs(full.jacobian[row * 2 + k]));
    }
  }

  auto message = [](CalibrationSetup s) {
    try {
      calibrate(s, CalibrationOptions{});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CalibrationSetup uneven = some;
  uneven.measured_modes.pop_back();
  EXPECT_NE(message(uneven).find("4 mode numbers for 5 frequencies"), std::string::npos) << message(uneven);
  CalibrationSetup descending = some;
  std::swap(descending.measured_modes[1], descending.measured_modes[2]);
  EXPECT_NE(message(descending).find("mode number 2 of frequency 3 (allowed: whole numbers 1..1000, ascending"),
            std::string::npos)
      << message(descending);
  CalibrationSetup zero = some;
  zero.measured_modes[0] = 0;
  EXPECT_NE(message(zero).find("mode number 0 of frequency 1"), std::string::npos) << message(zero);
}

TEST(Calibration, FitsEAndDensityWhenTheMassIsGiven) {
  const std::vector<Material> truth = perturbed(1.05, 0.97, 0.3, 1080.0);
  CalibrationSetup setup = synthetic_part(truth, 0.0, 9, 10);
  double mass = 0.0;
  for (MaterialIndex m : setup.layout.materials()) mass += truth[m - 1].density_kg_per_m3 * 1e-9;
  setup.measured_mass_kg = mass;
  CalibrationOptions options;
  options.fields = {MaterialField::kYoungsModulus, MaterialField::kDensity};
  const CalibrationResult r = calibrate(setup, options);
  ASSERT_EQ(r.status, CalibrationStatus::kConverged) << r.message;
  EXPECT_NEAR(r.model_mass_kg / mass, 1.0, 1e-6);
  // Exact data: E and density of both materials come back.
  ASSERT_EQ(r.parameters.size(), 4u);
  for (const FittedParameter& p : r.parameters) {
    const Material& t = truth[p.material - 1];
    const double exact = p.field == MaterialField::kYoungsModulus ? t.youngs_modulus_pa : t.density_kg_per_m3;
    EXPECT_NEAR(p.estimate / exact, 1.0, 1e-5) << p.material_name << " " << to_string(p.field);
  }
}

TEST(Calibration, AnEstimateAtItsBoundIsNotAFit) {
  // The part was measured 25 times below its nominal frequencies: E would have to fall by 625,
  // beyond the factor 100 a fit allows. The solver stops at the bound; that is no calibration.
  CalibrationSetup setup = synthetic_part(perturbed(1.0, 1.0), 0.0, 3, 6);
  for (double& f : setup.measured_hz) f /= 25.0;
  const CalibrationResult r = calibrate(setup, CalibrationOptions{});
  EXPECT_EQ(r.status, CalibrationStatus::kAtBound) << r.message;
  EXPECT_NE(r.message.find("soft E at its lower bound 1e+07 Pa"), std::string::npos) << r.message;
  ASSERT_EQ(r.parameters.size(), 2u);
  for (const FittedParameter& p : r.parameters) {
    EXPECT_EQ(p.bound, BoundReached::kLower) << p.material_name;
    EXPECT_DOUBLE_EQ(p.lower_bound, p.nominal / kCalibrationRangeFactor);
    EXPECT_DOUBLE_EQ(p.upper_bound, p.nominal * kCalibrationRangeFactor);
    EXPECT_NEAR(p.estimate / p.lower_bound, 1.0, 1e-6);
    EXPECT_FALSE(p.standard_error.has_value()) << "a standard error at a bound means nothing";
  }
  // Within reach (a factor 5 below: E / 25), the same fit converges inside its range.
  CalibrationSetup reachable = synthetic_part(perturbed(1.0, 1.0), 0.0, 3, 6);
  for (double& f : reachable.measured_hz) f /= 5.0;
  const CalibrationResult ok = calibrate(reachable, CalibrationOptions{});
  EXPECT_EQ(ok.status, CalibrationStatus::kConverged) << ok.message;
  for (const FittedParameter& p : ok.parameters) {
    EXPECT_EQ(p.bound, BoundReached::kNone);
    EXPECT_NEAR(p.estimate / p.nominal, 1.0 / 25.0, 1e-6);
  }
}

TEST(Calibration, RefusesWhatCannotBeFitted) {
  const CalibrationSetup setup = synthetic_part(perturbed(1.0, 1.0), 0.0, 5, 3);
  auto message = [&](CalibrationSetup s, CalibrationOptions o) {
    try {
      calibrate(s, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    } catch (const std::exception& e) {
      return std::string("other exception: ") + e.what();
    }
    return std::string("accepted");
  };
  CalibrationOptions both;
  both.fields = {MaterialField::kYoungsModulus, MaterialField::kDensity};
  const CalibrationSetup six = synthetic_part(perturbed(1.0, 1.0), 0.0, 5, 6);
  EXPECT_NE(message(six, both).find("--mass"), std::string::npos) << message(six, both);  // the scale ambiguity
  CalibrationOptions three;
  three.fields = {MaterialField::kYoungsModulus, MaterialField::kPoissonRatio};
  EXPECT_NE(message(setup, three).find("3 measurement(s) for 4 parameters"), std::string::npos) << message(setup, three);
  CalibrationSetup unsorted = setup;
  std::swap(unsorted.measured_hz[0], unsorted.measured_hz[1]);
  EXPECT_NE(message(unsorted, {}).find("ascending"), std::string::npos);
  // Numbered, the same frequencies are two modes the materials moved past each other (what a
  // pairing by shape can find): a fit, not an error.
  CalibrationSetup crossed = unsorted;
  crossed.measured_modes = {1, 2, 3};
  EXPECT_EQ(message(crossed, {}), "accepted");
  CalibrationSetup negative = setup;
  negative.measured_hz[0] = -5.0;
  EXPECT_NE(message(negative, {}).find("> 0"), std::string::npos);
  CalibrationSetup too_many = setup;  // more measured modes than the 16x4 part's model gives
  too_many.measured_hz.assign(700, 1.0);
  for (std::size_t i = 0; i < too_many.measured_hz.size(); ++i) too_many.measured_hz[i] = 100.0 + static_cast<double>(i);
  EXPECT_NE(message(too_many, {}).find("cannot be solved"), std::string::npos) << message(too_many, {});
  CalibrationSetup kilohertz = setup;  // measured in kHz, read as Hz: beyond any fit
  for (double& f : kilohertz.measured_hz) f *= 1e-3;
  EXPECT_NE(message(kilohertz, {}).find("mode 1 = "), std::string::npos) << message(kilohertz, {});
  EXPECT_NE(message(kilohertz, {}).find("times away from the nominal model's"), std::string::npos);
  CalibrationSetup denormal = setup;  // once: a residual that overflowed, "calibration failed"
  denormal.measured_hz[0] = 1e-320;
  EXPECT_NE(message(denormal, {}).find("times away"), std::string::npos) << message(denormal, {});
  CalibrationSetup light = setup;
  light.measured_mass_kg = 1e-12;
  EXPECT_NE(message(light, {}).find("--mass 1e-12 kg is more than 1000 times away"), std::string::npos)
      << message(light, {});
  CalibrationOptions unused;
  unused.materials = {3};
  EXPECT_NE(message(setup, unused).find("not used"), std::string::npos) << message(setup, unused);
  EXPECT_EQ(parse_material_field("rho", "--fit"), MaterialField::kDensity);
  EXPECT_THROW(parse_material_field("hardness", "--fit"), InputError);
}

}  // namespace
}  // namespace evovox::resonance
