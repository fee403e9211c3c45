// Chapters 5 and 6: robots that carry their own open-loop controller (layout "control"), the
// control decoder, and the (mu + lambda) engine with morphological innovation protection:
// selection, one network per mutation, the age and its change threshold, exact resume.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "evovox/core/evaluation_pool.h"
#include "evovox/cppn/control_decoder.h"
#include "evovox/engines/es_evolution.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/material_library.h"
#include "evovox/runs/distributed_evaluation.h"
#include "support/errors.h"

namespace evovox {
namespace {

// A cheap task whose fitness depends on body and controller: the share of muscle (material 2)
// plus the controller's frequency / 100 and the mean phase offset's cosine / 10.
class BodyAndControlTask : public core::Task {
 public:
  BodyAndControlTask() {
    description_.name = "body-and-control";
    description_.objectives = {{"score", "score", "1", core::Goal::kMaximize, "", 0}};
  }
  const core::TaskDescription& description() const override { return description_; }
  std::unique_ptr<core::TaskEvaluator> make_evaluator() const override { return std::make_unique<Evaluator>(); }

 private:
  struct Evaluator : core::TaskEvaluator {
    core::Evaluation evaluate(const VoxelLayout& phenotype) override {
      double muscle = 0.0;
      for (MaterialIndex m : phenotype.materials()) muscle += m == 2 ? 1.0 : 0.0;
      double score = muscle / static_cast<double>(phenotype.materials().size());
      if (const auto& c = phenotype.control()) {
        double mean = 0.0;
        for (double p : c->phase_offsets_rad) mean += p / static_cast<double>(c->phase_offsets_rad.size());
        score += c->frequency_hz / 100.0 + std::cos(mean) / 10.0;
      }
      core::Evaluation e;
      e.valid = true;
      e.fitness = score;
      e.objectives = {score};
      e.status = "ok";
      return e;
    }
  };
  core::TaskDescription description_;
};

cppn::DecoderSpec body_decoder() { return {cppn::DecoderKind::kPresenceBinary, {1, 2}, std::nullopt}; }

engines::EsOptions small_es(engines::Protection protection) {
  engines::EsOptions o;
  o.parents = 6;
  o.offspring = 6;
  o.protection = protection;
  return o;
}

TEST(ControlDecoder, PhasesAreOutputTimesPiAndTheMeanOutputSetsTheFrequency) {
  const cppn::ControlDecoderSpec spec;  // 5 and 10 Hz
  for (const auto& [mean, hz] : {std::pair{-0.9, 5.0}, std::pair{-0.5, 5.0}, std::pair{0.0, 7.5}, std::pair{0.25, 8.75},
                                 std::pair{0.5, 10.0}, std::pair{1.0, 10.0}}) {
    Eigen::ArrayXXd out(4, 2);
    out << 0.5, mean - 0.1, -1.0, mean + 0.1, 0.0, mean, 1.0, mean;
    const ActuationControl c = cppn::decode_control(spec, out);
    EXPECT_NEAR(c.frequency_hz, hz, 1e-12) << mean;
    EXPECT_NEAR(c.phase_offsets_rad[0], 0.5 * std::numbers::pi, 1e-12);
    EXPECT_NEAR(c.phase_offsets_rad[1], -std::numbers::pi, 1e-12);
  }
}

TEST(LayoutControl, SurvivesTheFileAndTheWireAndIsPartOfThePhenotype) {
  VoxelLayout robot(GridSize{2, 2, 1}, 0.01, MaterialIndex{1});
  robot.set_control(ActuationControl{7.5, {0.1, -0.2, 0.3, 3.0}});
  const VoxelLayout back = VoxelLayout::from_json_text(robot.to_json_text(), "robot.json");
  ASSERT_TRUE(back.control());
  EXPECT_EQ(*back.control(), *robot.control());
  const VoxelLayout wired = runs::decode_layout(runs::encode_layout(robot));
  EXPECT_EQ(wired.control(), robot.control());
  VoxelLayout plain(GridSize{2, 2, 1}, 0.01, MaterialIndex{1});
  EXPECT_FALSE(runs::decode_layout(runs::encode_layout(plain)).control());
  // The evaluation cache tells the same body with another controller apart.
  BodyAndControlTask task;
  core::EvaluationPool pool(task, 1);
  const auto e = pool.evaluate({plain, robot});
  EXPECT_NE(e[0].fitness, e[1].fitness);
  EXPECT_EQ(pool.evaluations(), 2);
  // Bad controllers are refused naming the field.
  EXPECT_NE(test::input_error_of([&] { robot.set_control(ActuationControl{0.0, {0, 0, 0, 0}}); }).find("frequency_hz"),
            std::string::npos);
  const std::string short_list = test::input_error_of([&] {
    VoxelLayout::from_json_text(R"({"size": [2, 1, 1], "voxel_size_m": 0.01, "control": {"frequency_hz": 5,
        "phase_offsets_rad": [0.1]}, "layers": [["11"]]})",
                                "short.json");
  });
  EXPECT_NE(short_list.find("short.json: field 'control'"), std::string::npos) << short_list;
  EXPECT_NE(short_list.find("1 phase offsets for 2 grid voxels"), std::string::npos) << short_list;
}

TEST(LocomotionControl, TheRobotsOwnPhasesAndFrequencyDriveIt) {
  const MaterialLibrary library = MaterialLibrary::builtin("soft-robot");
  locomotion::LocomotionOptions options;
  options.actuation_cycles = 2;
  options.settle_time_s = 0.1;
  // A 4 x 2 x 2 bar of muscle: in phase it breathes; with a travelling wave along x it moves.
  VoxelLayout bar(GridSize{4, 2, 2}, 0.01, MaterialIndex{1});
  const auto with_wave = [&](double frequency, double step) {
    VoxelLayout robot = bar;
    std::vector<double> phases(bar.materials().size());
    for (int z = 0; z < 2; ++z)
      for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x) phases[bar.linear_index(x, y, z)] = step * x;
    robot.set_control(ActuationControl{frequency, phases});
    return robot;
  };
  const auto uniform = locomotion::simulate_locomotion(with_wave(4.0, 0.0), library, options);
  const auto wave = locomotion::simulate_locomotion(with_wave(4.0, std::numbers::pi / 2), library, options);
  const auto fast = locomotion::simulate_locomotion(with_wave(8.0, std::numbers::pi / 2), library, options);
  ASSERT_EQ(wave.status, softbody::SimulationStatus::kCompleted) << wave.message;
  EXPECT_NE(wave.displacement_voxels, uniform.displacement_voxels);
  // Two cycles at 8 Hz last half as long as at 4 Hz.
  EXPECT_NEAR(fast.simulated_time_s - options.settle_time_s, 0.5 * (wave.simulated_time_s - options.settle_time_s), 1e-3);
}

TEST(LocomotionControl, ARobotWhoseOwnFrequencyAsksForTooManyStepsIsRefused) {
  // 10 cycles at the lowest frequency a controller may name: about 4e10 steps of 2e-4 s.
  VoxelLayout robot(GridSize{2, 2, 2}, 0.01, MaterialIndex{1});
  robot.set_control(ActuationControl{1e-6, std::vector<double>(8, 0.0)});
  const std::string message = test::input_error_of([&] {
    locomotion::simulate_locomotion(robot, MaterialLibrary::builtin("soft-robot"), locomotion::LocomotionOptions{});
  });
  EXPECT_NE(message.find("more than the 1e+08 allowed"), std::string::npos) << message;
}

TEST(EsSelection, TruncationWithoutProtectionParetoOnFitnessAndAgeWithIt) {
  BodyAndControlTask task;
  core::EvaluationPool pool(task, 1);
  engines::EsOptions o = small_es(engines::Protection::kNone);
  o.parents = 2;
  o.offspring = 2;
  const engines::EsEvolution plain(o, cppn::chapter2_inputs(), body_decoder(), {}, GridSize{3, 3, 3}, 0.01, pool, 1);
  // fitness 0.9 (age 50), 0.8 (age 40), 0.5 (age 0), 0.4 (age 45)
  const std::vector<double> fitness{0.9, 0.8, 0.5, 0.4};
  const std::vector<int> ages{50, 40, 0, 45};
  EXPECT_EQ(plain.select(fitness, ages), (std::vector<std::size_t>{0, 1}));
  o.protection = engines::Protection::kMorphology;
  const engines::EsEvolution protected_run(o, cppn::chapter2_inputs(), body_decoder(), {}, GridSize{3, 3, 3}, 0.01, pool, 1);
  // Front 0: 0.9 (the fittest), 0.8 (fitter than 0.5, younger than 0.9) and 0.5 (the youngest);
  // the fittest two of it are kept.
  EXPECT_EQ(protected_run.select(fitness, ages), (std::vector<std::size_t>{0, 1}));
  // A young newcomer survives over an old, slightly fitter individual that an older, fitter one
  // dominates.
  EXPECT_EQ(protected_run.select({0.9, 0.85, 0.3}, {50, 60, 0}), (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(plain.select({0.9, 0.85, 0.3}, {50, 60, 0}), (std::vector<std::size_t>{0, 1}));
}

TEST(EsMutation, ChangesOneNetworkAndThePhenotypeAndResetsTheAgeOfWhatChanged) {
  BodyAndControlTask task;
  core::EvaluationPool pool(task, 1);
  for (const engines::Frozen frozen : {engines::Frozen::kNone, engines::Frozen::kBody, engines::Frozen::kControl}) {
    engines::EsOptions o = small_es(engines::Protection::kNone);
    o.frozen = frozen;
    std::set<bool> networks;
    engines::EsEvolution es(o, cppn::chapter2_inputs(), body_decoder(), {}, GridSize{4, 4, 4}, 0.01, pool, 7,
                            [](const VoxelLayout& robot) { return robot.occupied_count() >= 8; });
    engines::DualGenome parent = es.population().front();
    parent.body_age = parent.control_age = 9;
    const VoxelLayout parent_phenotype = es.decode(parent);
    for (int k = 0; k < 40; ++k) {
      bool body = false;
      const engines::DualGenome child = es.mutate(parent, parent_phenotype, &body);
      networks.insert(body);
      EXPECT_TRUE(body ? child.control == parent.control : child.body == parent.body) << "one network only";
      const VoxelLayout phenotype = es.decode(child);
      EXPECT_TRUE(phenotype.materials() != parent_phenotype.materials() || phenotype.control() != parent_phenotype.control());
      EXPECT_GE(phenotype.occupied_count(), 8u) << "accepted robots only";
      // Any change resets the age of what changed (threshold 0); the other keeps its age.
      if (body) {
        EXPECT_EQ(child.control_age, 9);
        EXPECT_EQ(child.body_age, phenotype.materials() != parent_phenotype.materials() ? 0 : 9);
      } else {
        EXPECT_EQ(child.body_age, 9);
        EXPECT_EQ(child.control_age, 0);
      }
    }
    const std::set<bool> expected = frozen == engines::Frozen::kNone   ? std::set<bool>{false, true}
                                    : frozen == engines::Frozen::kBody ? std::set<bool>{false}
                                                                       : std::set<bool>{true};
    EXPECT_EQ(networks, expected) << "networks mutated (true: the body)";
  }
}

TEST(EsMutation, AChangeBelowTheThresholdKeepsTheBodysAge) {
  BodyAndControlTask task;
  core::EvaluationPool pool(task, 1);
  engines::EsOptions o = small_es(engines::Protection::kMorphology);
  o.frozen = engines::Frozen::kControl;
  o.change_threshold = 0.4;  // 6.2.10's larger threshold
  engines::EsEvolution es(o, cppn::chapter2_inputs(), body_decoder(), {}, GridSize{4, 4, 4}, 0.01, pool, 3);
  engines::DualGenome parent = es.population().front();
  parent.body_age = 5;
  const VoxelLayout before = es.decode(parent);
  int reset = 0, kept = 0;
  for (int k = 0; k < 60; ++k) {
    const engines::DualGenome child = es.mutate(parent, before, nullptr);
    const VoxelLayout after = es.decode(child);
    std::size_t changed = 0;
    for (std::size_t v = 0; v < after.materials().size(); ++v) changed += after.materials()[v] != before.materials()[v];
    const bool large = changed >= 0.4 * 64;
    EXPECT_EQ(child.body_age, large && changed > 0 ? 0 : 5) << changed << " voxels changed";
    (large ? reset : kept)++;
  }
  EXPECT_GT(kept, 0);
}

TEST(EsEvolution, ImprovesAndResumesExactly) {
  BodyAndControlTask task;
  for (const engines::Protection protection : {engines::Protection::kNone, engines::Protection::kMorphology}) {
    core::EvaluationPool pool_a(task, 2), pool_b(task, 1);
    const engines::EsOptions o = small_es(protection);
    engines::EsEvolution whole(o, cppn::chapter2_inputs(), body_decoder(), {}, GridSize{4, 4, 4}, 0.01, pool_a, 11);
    for (int g = 0; g < 12; ++g) whole.step();
    engines::EsEvolution first(o, cppn::chapter2_inputs(), body_decoder(), {}, GridSize{4, 4, 4}, 0.01, pool_b, 11);
    for (int g = 0; g < 5; ++g) first.step();
    const nlohmann::json saved = nlohmann::json::parse(first.checkpoint().dump());
    core::EvaluationPool pool_c(task, 2);
    engines::EsEvolution resumed(o, cppn::chapter2_inputs(), body_decoder(), {}, GridSize{4, 4, 4}, 0.01, pool_c, 99);
    resumed.restore(saved, "checkpoint.json");
    for (int g = 5; g < 12; ++g) resumed.step();
    ASSERT_EQ(resumed.history().size(), whole.history().size());
    for (std::size_t g = 0; g < whole.history().size(); ++g) {
      EXPECT_EQ(resumed.history()[g].best_fitness, whole.history()[g].best_fitness) << "generation " << g;
      EXPECT_EQ(resumed.history()[g].median_fitness, whole.history()[g].median_fitness) << "generation " << g;
    }
    EXPECT_EQ(resumed.best_body_age(), whole.best_body_age());
    EXPECT_GT(whole.history().back().best_ever_fitness, whole.history().front().best_fitness);
    // A damaged checkpoint is refused naming the field.
    nlohmann::json broken = saved;
    broken["engine"]["population"].erase(0);
    EXPECT_NE(test::input_error_of([&] { resumed.restore(broken, "broken.json"); }).find("/engine/population"),
              std::string::npos);
  }
}

TEST(EsOptions, RefuseInconsistentSettings) {
  std::string error;
  engines::EsOptions o;
  o.offspring = 30;  // not a multiple of 25
  EXPECT_FALSE(o.IsValid(&error));
  o = {};
  o.frozen = engines::Frozen::kBody;
  o.protection = engines::Protection::kMorphology;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("frozen body"), std::string::npos) << error;
  o = {};
  o.change_threshold = 1.5;
  EXPECT_FALSE(o.IsValid(&error));
}

}  // namespace
}  // namespace evovox
