// Run settings: one serializer for config.json and --config files, enums by name with the
// allowed names in errors, and a run's task rebuilt from its config.json alone (what a worker
// process does) evaluating exactly as the run's own task.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "evovox/materials/input_error.h"
#include "evovox/runs/distributed_evaluation.h"
#include "evovox/runs/nearest_names.h"
#include "evovox/runs/robot_settings.h"
#include "evovox/runs/task_from_config.h"
#include "evovox/runs/tune_settings.h"
#include "support/errors.h"
#include "support/files.h"
#include "support/layouts.h"

namespace evovox::runs {
namespace {

// Under ctest every test's scratch directory lies in its build's tests/tmp, so that two builds'
// suites running at once never share one (tests/CMakeLists.txt). Run by hand, outside ctest,
// the programs use the system's temporary directory and this check is skipped.
TEST(TestScratch, IsTheBuildsOwnUnderCtest) {
  const char* expected = std::getenv("EVOVOX_TEST_TMPDIR");
  if (expected == nullptr) GTEST_SKIP() << "not run by ctest";
  EXPECT_EQ(std::filesystem::temp_directory_path(), std::filesystem::path(expected));
  const std::filesystem::path dir = test::fresh_directory("scratch-check");
  EXPECT_EQ(dir.parent_path(), std::filesystem::path(expected));
  std::filesystem::remove_all(dir);
}

using test::input_error_of;

TuneSettings small_tune() {
  TuneSettings s;
  s.shape = "12x3";
  s.modes = 4;
  s.weights = resonance::ErrorWeighting::kQuadratic;
  return s;
}

TEST(RunSettings, TuneConfigRoundTripsByName) {
  const TuneSettings s = small_tune();
  const nlohmann::json doc = tune_settings_table().to_json(s);
  EXPECT_EQ(doc["weights"], "quadratic");
  EXPECT_EQ(doc["selection"], "fitness");
  EXPECT_EQ(doc["encoding"], "cppn");
  EXPECT_EQ(doc["task"], "resonance");
  TuneSettings back;
  tune_settings_table().apply(back, doc, "config.json");
  EXPECT_EQ(tune_settings_table().to_json(back), doc);
}

// The suggestions of "did you mean": the nearest names only, none when every name is far.
TEST(RunSettings, NearestNamesAreTheClosestMisspellings) {
  const std::vector<std::string> known{"generations", "population", "seed", "selection", "cycles", "shape", "starts"};
  EXPECT_EQ(nearest_names("generatoins", known), std::vector<std::string>{"generations"});  // a swap counts one
  EXPECT_EQ(nearest_names("generation", known), std::vector<std::string>{"generations"});
  EXPECT_EQ(nearest_names("seeds", known), std::vector<std::string>{"seed"});
  EXPECT_EQ(nearest_names("shapes", known), std::vector<std::string>{"shape"});  // not starts, three away
  EXPECT_EQ(nearest_names("popsize", known), std::vector<std::string>{});  // too far from population
  EXPECT_EQ(nearest_names("", known), std::vector<std::string>{});
  EXPECT_EQ(did_you_mean("cycle", known), "; did you mean cycles?");
  EXPECT_EQ(did_you_mean("start", {"starts", "stars"}), "; did you mean starts or stars?");
  EXPECT_EQ(did_you_mean("xyz", known), "");
}

TEST(RunSettings, UnknownNamesAndKeysNameTheFileFieldAndChoices) {
  TuneSettings s;
  EXPECT_EQ(input_error_of([&] { tune_settings_table().apply(s, {{"weights", "cubic"}}, "f.json"); }),
            "f.json: field 'weights' = 'cubic' (allowed: linear, quadratic, uniform, first)");
  EXPECT_NE(input_error_of([&] { tune_settings_table().apply(s, {{"modez", 3}}, "f.json"); })
                .find("unknown setting 'modez'; did you mean modes? (known: "),
            std::string::npos);
  EXPECT_NE(input_error_of([&] { tune_settings_table().apply(s, {{"modes", "three"}}, "f.json"); })
                .find("f.json: field 'modes' has the wrong type"),
            std::string::npos);
  RobotSettings r;
  EXPECT_NE(input_error_of([&] { robot_settings_table().apply(r, {{"penalty", "weight"}}, "r.json"); })
                .find("allowed: none, voxels, actuated, links"),
            std::string::npos);
  // Values no option check covers are refused once, when the problem is built.
  TuneSettings bad = small_tune();
  bad.modes = 0;
  EXPECT_NE(input_error_of([&] { build_problem(bad); }).find("modes = 0 is outside the allowed range 1..100"), std::string::npos);
}

TEST(RunSettings, TomlFilesTakeEachSettingsType) {
  const auto dir = test::fresh_directory("evovox_runs_toml");
  // Optional settings (unset by default) take the type their literal has: an integer, a number, text.
  std::ofstream(dir / "r.toml") << "shape = \"3x3x3\"\nself_collision = true\ncycles = 4\npenalty = \"links\"\n"
                                   "min_muscle_grid = 0.05\nmin_fill = 1\nmaterials = \"electro\"\n";
  const RobotSettings r = robot_settings_table().from_file(dir / "r.toml", RobotSettings{});
  EXPECT_EQ(r.shape, "3x3x3");
  EXPECT_TRUE(r.self_collision);
  EXPECT_EQ(r.cycles, 4);
  EXPECT_EQ(r.penalty, locomotion::Penalty::kLinks);
  EXPECT_EQ(r.min_muscle_grid, 0.05);
  EXPECT_EQ(r.min_fill, 1.0);
  EXPECT_EQ(r.materials, "electro");
  std::ofstream(dir / "fraction.toml") << "population = 2.5\n";
  EXPECT_NE(input_error_of([&] { robot_settings_table().from_file(dir / "fraction.toml", RobotSettings{}); })
                .find("field 'population' = 2.5 is not an integer"),
            std::string::npos);
  std::ofstream(dir / "bad.toml") << "self_collision = maybe\n";
  EXPECT_NE(input_error_of([&] { robot_settings_table().from_file(dir / "bad.toml", RobotSettings{}); })
                .find("is not a boolean (true, false)"),
            std::string::npos);
}

// The opt-in selection settings of robot runs survive config.json and TOML, and are refused
// where they cannot apply, naming the field: step_tolerance (unset = one simulation per robot, or
// a tolerance; the assertions of the test of its three-state default, reverted, that still hold)
// and survival_fraction.
TEST(RunSettings, StepToleranceAndSurvivalFractionRoundTripAndAreRefusedWhereTheyCannotApply) {
  EXPECT_FALSE(RobotSettings{}.task_defaults().step_tolerance);
  for (const std::optional<double>& state : {std::optional<double>{}, std::optional<double>{0.05}}) {
    RobotSettings s;
    s.step_tolerance = state;
    s.survival_fraction = 0.25;
    RobotSettings back;
    robot_settings_table().apply(back, robot_settings_table().to_json(s), "config.json");
    EXPECT_EQ(back.step_tolerance, state) << robot_settings_table().to_json(s).dump();
    EXPECT_EQ(back.survival_fraction, 0.25);
  }
  const auto dir = test::fresh_directory("evovox_runs_opt_in_toml");
  std::ofstream(dir / "tight.toml") << "step_tolerance = 0.01\nsurvival_fraction = 0.2\n";
  const RobotSettings tight = robot_settings_table().from_file(dir / "tight.toml", RobotSettings{});
  EXPECT_EQ(tight.step_tolerance, std::optional<double>{0.01});
  EXPECT_EQ(tight.survival_fraction, 0.2);
  std::ofstream(dir / "tune.toml") << "survival_fraction = 0.5\n";
  EXPECT_EQ(tune_settings_table().from_file(dir / "tune.toml", TuneSettings{}).survival_fraction, 0.5);
  std::ofstream(dir / "bad.toml") << "step_tolerance = \"loose\"\n";
  EXPECT_NE(input_error_of([&] { robot_settings_table().from_file(dir / "bad.toml", RobotSettings{}); }).find("step_tolerance"),
            std::string::npos);
  std::string error;
  RobotSettings caged;
  caged.task = "cage-move";
  caged.step_tolerance = 0.02;
  EXPECT_FALSE(caged.task_defaults().IsValid(&error));
  EXPECT_NE(error.find("step_tolerance checks a walking robot's displacement"), std::string::npos) << error;
  RobotSettings es;
  es.engine = "es";
  es.survival_fraction = 0.2;
  EXPECT_FALSE(es.task_defaults().IsValid(&error));
  EXPECT_NE(error.find("survival_fraction applies to engine = neat"), std::string::npos) << error;
  TuneSettings direct;
  direct.encoding = engines::Encoding::kDirect;
  direct.survival_fraction = 0.2;
  EXPECT_FALSE(direct.IsValid(&error));
  EXPECT_NE(error.find("encoding must be cppn"), std::string::npos) << error;
  direct.encoding = engines::Encoding::kCppn;
  direct.survival_fraction = 0.0;
  EXPECT_FALSE(direct.IsValid(&error));
  EXPECT_NE(error.find("survival_fraction = 0.0 is outside the allowed range (0, 1]"), std::string::npos) << error;
}

TEST(RunSettings, GradientSettingsAndOptionalLimitsRoundTrip) {
  TuneSettings s = small_tune();
  nlohmann::json doc = tune_settings_table().to_json(s);
  EXPECT_TRUE(doc["max_stiff_fraction"].is_null());  // absent limits are null, not a sentinel
  EXPECT_EQ(doc["method"], "evolution");
  EXPECT_EQ(doc["optimizer"], "mma");
  s.method = TuneMethod::kHybrid;
  s.optimizer = gradient::Algorithm::kCcsaq;
  s.max_stiff_fraction = 0.4;
  s.avoid = {"20000:24000"};
  doc = tune_settings_table().to_json(s);
  EXPECT_EQ(doc["method"], "hybrid");
  EXPECT_EQ(doc["max_stiff_fraction"], 0.4);
  TuneSettings back;
  tune_settings_table().apply(back, doc, "config.json");
  EXPECT_EQ(tune_settings_table().to_json(back), doc);
  tune_settings_table().apply(back, {{"max_stiff_fraction", nullptr}}, "config.json");
  EXPECT_FALSE(back.max_stiff_fraction.has_value());
  // TOML: an optional limit is a number there.
  const auto dir = test::fresh_directory("evovox_runs_gradient_toml");
  std::ofstream(dir / "g.toml") << "method = \"gradient\"\nmax_mass_kg = 0.0005\nstarts = 6\nbudget = 900\n";
  const TuneSettings t = tune_settings_table().from_file(dir / "g.toml", TuneSettings{});
  EXPECT_EQ(t.method, TuneMethod::kGradient);
  ASSERT_TRUE(t.max_mass_kg.has_value());
  EXPECT_DOUBLE_EQ(*t.max_mass_kg, 0.0005);
  EXPECT_EQ(t.gradient_options().starts, 6);
  EXPECT_EQ(t.gradient_options().budget, 900);
  // The problem carries them to the task; bad values are refused with the field.
  const TuneProblem problem = build_problem(s);
  EXPECT_EQ(problem.task->setup().bands.size(), 1u);
  EXPECT_EQ(problem.gradient.algorithm, gradient::Algorithm::kCcsaq);
  TuneSettings bad = small_tune();
  bad.max_stiff_fraction = 1.5;
  EXPECT_NE(input_error_of([&] { build_problem(bad); }).find("max_stiff_fraction = 1.5"), std::string::npos);
  bad = small_tune();
  bad.method = TuneMethod::kGradient;  // a NEAT run does not read the gradient settings
  bad.starts = 0;
  EXPECT_NE(input_error_of([&] { build_problem(bad); }).find("starts = 0"), std::string::npos);
  bad = small_tune();
  bad.avoid = {"300"};
  EXPECT_NE(input_error_of([&] { build_problem(bad); }).find("--avoid: '300' is not a band"), std::string::npos);
}

TEST(TaskFromConfig, RebuildsTheResonanceTaskOfARun) {
  const TuneSettings s = small_tune();
  const TuneProblem problem = build_problem(s);
  const std::shared_ptr<core::Task> rebuilt = task_from_config(tune_settings_table().to_json(s), "config.json");
  ASSERT_NE(rebuilt, nullptr);
  EXPECT_EQ(rebuilt->name(), "resonance");
  EXPECT_EQ(rebuilt->description().objectives, problem.task->description().objectives);
  auto ours = problem.task->make_evaluator();
  auto theirs = rebuilt->make_evaluator();
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const VoxelLayout layout = test::random_layout({12, 3, 1}, seed);
    const core::Evaluation a = ours->evaluate(layout), b = theirs->evaluate(layout);
    EXPECT_TRUE(a.valid);
    EXPECT_EQ(a.fitness, b.fitness);
    EXPECT_EQ(a.objectives, b.objectives);
  }
}

TEST(TaskFromConfig, RebuildsTheLocomotionTaskAndRefusesUnknownTasks) {
  RobotSettings s;
  s.shape = "3x3x3";
  s.cycles = 2;
  s.settle_s = 0.1;
  const std::shared_ptr<core::Task> rebuilt = task_from_config(robot_settings_table().to_json(s), "config.json");
  EXPECT_EQ(rebuilt->name(), "locomotion");
  const RobotProblem problem = build_problem(s);
  const VoxelLayout robot = test::random_layout({3, 3, 3}, 4, {4, 0.0, 0.01});
  EXPECT_EQ(rebuilt->make_evaluator()->evaluate(robot).fitness, problem.task->make_evaluator()->evaluate(robot).fitness);

  // The cage tasks of chapter 3, from the same settings.
  s.task = "cage-move";
  s.cage = "9x9x6";
  s.aperture = 4;
  const std::shared_ptr<core::Task> caged = task_from_config(robot_settings_table().to_json(s), "config.json");
  EXPECT_EQ(caged->name(), "cage-move");
  EXPECT_EQ(caged->make_evaluator()->evaluate(robot).objectives, build_problem(s).task->make_evaluator()->evaluate(robot).objectives);
  s.cage = "9x8x6";
  EXPECT_NE(input_error_of([&] { build_problem(s); }).find("square"), std::string::npos);
  s.cage = "9x9x6";
  s.aperture = 8;
  EXPECT_NE(input_error_of([&] { build_problem(s); }).find("aperture"), std::string::npos);

  // A saved run's config is rebuilt as it was run: without the grid's muscle rule (and in the
  // first physics model) when it predates them, with the engine's defaults otherwise.
  RobotSettings es;
  es.engine = "es";
  nlohmann::json saved = robot_settings_table().to_json(es.task_defaults());
  const auto rules_of = [](const std::shared_ptr<core::Task>& task) {
    return std::dynamic_pointer_cast<locomotion::LocomotionTask>(task)->options();
  };
  EXPECT_EQ(rules_of(task_from_config(saved, "config.json")).rules.min_muscle_grid_fraction, 0.05);
  saved.erase("min_muscle_grid");
  saved.erase("physics");
  const locomotion::LocomotionOptions old = rules_of(task_from_config(saved, "config.json"));
  EXPECT_EQ(old.rules.min_muscle_grid_fraction, 0.0);
  EXPECT_EQ(old.rules.min_fill_fraction, 0.1);
  EXPECT_EQ(old.physics.model, softbody::PhysicsModel::kClassic);
  // A voxelyze run saved before physics_revision 2 was made with today's voxelyze-mid-frame; one
  // saved since, with Voxelyze's frames. Another revision is refused, naming the field.
  saved = robot_settings_table().to_json(es.task_defaults());
  EXPECT_EQ(saved["physics_revision"], softbody::kPhysicsRevision);
  EXPECT_EQ(rules_of(task_from_config(saved, "config.json")).physics.model, softbody::PhysicsModel::kVoxelyze);
  saved.erase("physics_revision");
  EXPECT_EQ(rules_of(task_from_config(saved, "config.json")).physics.model, softbody::PhysicsModel::kVoxelyzeMidFrame);
  saved["physics"] = "voxelyze-corrected";
  EXPECT_EQ(rules_of(task_from_config(saved, "config.json")).physics.model, softbody::PhysicsModel::kVoxelyzeCorrected);
  saved["physics_revision"] = 7;
  EXPECT_NE(input_error_of([&] { task_from_config(saved, "config.json"); }).find("physics_revision = 7"), std::string::npos);

  EXPECT_EQ(input_error_of([] { task_from_config({{"task", "juggling"}}, "c.json"); }),
            "c.json: field 'task' = 'juggling' (allowed: resonance, locomotion, cage-reach, cage-move, electro)");
  EXPECT_NE(input_error_of([] { task_from_config({{"shape", "4x4"}}, "c.json"); }).find("field 'task' is missing"),
            std::string::npos);
}

}  // namespace
}  // namespace evovox::runs

// The wire format of evaluations shared across MPI ranks: layouts and evaluations come back bit
// for bit (tests/mpi/runs_across_ranks.sh runs the ranks themselves).
namespace evovox::runs {
namespace {

TEST(DistributedEvaluation, LayoutsAndEvaluationsSurviveTheWire) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const VoxelLayout layout = test::random_layout({3 + static_cast<int>(seed), 4, 2}, seed, {4, 0.2, 0.003 * seed});
    const VoxelLayout back = decode_layout(encode_layout(layout));
    EXPECT_EQ(back.size().nx, layout.size().nx);
    EXPECT_EQ(back.size().ny, layout.size().ny);
    EXPECT_EQ(back.size().nz, layout.size().nz);
    EXPECT_EQ(back.voxel_size_m(), layout.voxel_size_m());
    EXPECT_EQ(back.materials(), layout.materials());
  }
  core::Evaluation e;
  e.fitness = 3.25;
  e.valid = true;
  e.objectives = {0.1, -2.0 / 3.0};
  e.measurements = {1e-300, 7.0, -0.0};
  e.status = std::string("ok, with \0 and , inside", 23);
  const core::Evaluation back = decode_evaluation(encode_evaluation(e));
  EXPECT_EQ(back.fitness, e.fitness);
  EXPECT_EQ(back.valid, e.valid);
  EXPECT_EQ(back.objectives, e.objectives);
  EXPECT_EQ(back.measurements, e.measurements);
  EXPECT_EQ(back.status, e.status);
  EXPECT_THROW(decode_evaluation(encode_evaluation(e).substr(0, 5)), std::runtime_error);
  EXPECT_THROW(decode_layout(encode_layout(VoxelLayout(GridSize{2, 2, 2}, 0.01)).substr(0, 24)), std::runtime_error);
}

}  // namespace
}  // namespace evovox::runs
