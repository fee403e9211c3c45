// evovox tune --method gradient|hybrid|lsq: gradient design of a layout whose frequencies match
// the targets (engines/gradient), wired to the resonance task and the run directory.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/core/run_files.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/geometry/picture.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/input_error.h"
#include "progress.h"
#include "run_inputs.h"
#include "tune_runs.h"

namespace evovox::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

}  // namespace

int run_design(const runs::TuneSettings& settings, const runs::TuneProblem& problem, const fs::path& dir, bool resume,
               runs::RankWorkers* remote) {
  const auto began = std::chrono::steady_clock::now();
  const resonance::ResonanceTask& task = *problem.task;
  const resonance::ResonanceSetup& setup = task.setup();
  const runs::RunDirectory directory(dir, resume);  // locked until the run returns
  const fs::path checkpoint_path = directory.checkpoint();
  const std::string method(core::name_of(settings.method));
  core::EvaluationPool pool(task, settings.threads);
  pool.set_remote_workers(remote);
  json state = resume ? read_checkpoint_json(checkpoint_path) : json{{"method", method}};
  if (!state.contains("method") || !state["method"].is_string() || state["method"].get<std::string>() != method) {
    throw InputError(checkpoint_path.string() + ": field 'method' is not '" + method + "' (the run's config.json)");
  }
  for (const auto& [key, value] : state.items()) {
    const bool known = key == "method" || ((key == "neat" || key == "gradient") && value.is_object()) ||
                       (key == "neat_done" && value.is_boolean());
    if (!known) {
      throw InputError(checkpoint_path.string() + ": field '/" + key +
                       "' is not part of a gradient run's checkpoint (method, neat and gradient objects, neat_done boolean)");
    }
  }
  record_run_config(dir, settings, setup);
  auto save = [&]() { write_file_atomically(checkpoint_path, state.dump() + "\n"); };

  // Step 1 (hybrid only): CPPN-NEAT for its share of the budget; its best layout starts the
  // gradient method.
  gradient::GradientOptions options = problem.gradient;
  options.seed = static_cast<std::uint64_t>(settings.seed);  // this run's (out/seed-N of --runs K)
  std::optional<std::vector<double>> initial;
  json hybrid_record;
  if (settings.method == runs::TuneMethod::kHybrid) {
    const long neat_budget = static_cast<long>(settings.hybrid_share * static_cast<double>(settings.budget));
    const VoxelLayout& envelope = setup.envelope;
    engines::CppnEvolution neat(problem.neat, problem.inputs, problem.decoder, envelope.size(), envelope.voxel_size_m(),
                                pool, static_cast<std::uint64_t>(settings.seed));
    neat.set_objectives_of(task.description());
    if (state.contains("neat")) {
      with_checkpoint_context(checkpoint_path, [&]() { neat.restore(state["neat"], checkpoint_path.string()); });
      neat.check_restored_against(task.description(), checkpoint_path.string() + ": field '/neat'");
    }
    const Progress progress(static_cast<int>(neat_budget), settings.quiet, "NEAT solves");
    while (!state.value("neat_done", false) && neat.generation() < settings.generations) {
      const core::GenerationStats& stats = neat.step();
      progress.update(static_cast<int>(std::min(stats.evaluations, neat_budget)),
                      "best loss " + std::to_string(1.0 / std::max(stats.best_ever_fitness, 1e-300)));
      if (stats.evaluations >= neat_budget) break;
      if (neat.generation() % settings.checkpoint_every == 0) {
        state["neat"] = neat.checkpoint();
        save();
      }
    }
    if (!neat.best()) {
      std::fprintf(stderr, "evovox: CPPN-NEAT found no valid layout (every modal solve failed)\n");
      return kExitComputationFailed;
    }
    state["neat"] = neat.checkpoint();
    state["neat_done"] = true;
    save();
    const long neat_solves = neat.history().back().evaluations;
    initial = task.design_of(neat.best()->phenotype);
    // What NEAT left (validated to hold the gradient method's starts: TuneSettings::IsValid).
    options.budget = settings.budget - neat_solves;
    hybrid_record = {{"neat_generations", neat.generation()},
                     {"neat_solves", neat_solves},
                     {"neat_best_loss", task.loss(neat.best()->evaluation)},
                     {"gradient_budget", options.budget}};
  }

  // Step 2: the gradient method, checkpointed after every start.
  gradient::GradientDesign design(task, pool, options, initial);
  design.set_remote_starts(remote);
  if (state.contains("gradient")) {
    with_checkpoint_context(checkpoint_path, [&]() { design.restore(state["gradient"], checkpoint_path.string()); });
  }
  const Progress progress(static_cast<int>(options.budget), settings.quiet, "solves");
  const gradient::GradientSummary summary = design.run(
      [&](long solves, double best_loss) {
        progress.update(static_cast<int>(std::min(solves, options.budget)), "best loss " + std::to_string(best_loss));
      },
      [&](const json& checkpoint) {
        state["gradient"] = checkpoint;
        save();
      });
  state["gradient"] = design.checkpoint();
  save();
  if (summary.termination == gradient::Termination::kFailed) {
    std::fprintf(stderr, "evovox: the gradient method failed: %s\n", summary.message.c_str());
    return kExitComputationFailed;
  }

  // Step 3: the printable layout and its records, as every tuning run writes them.
  const VoxelLayout layout = task.phenotype(summary.final_design);
  core::BestIndividual best{json{{"design", summary.final_design}}, layout, summary.final_evaluation, -1};
  json best_doc = core::best_record(task, best);
  {
    VoxelLayout saved = layout;
    saved.set_library(std::make_shared<const MaterialLibrary>(setup.library));
    best_doc["layout"] = json::parse(saved.to_json_text());
  }
  write_file_atomically(dir / "best.json", best_doc.dump(2) + "\n");
  write_layout_files(dir, setup, layout);

  // Step 4: the best continuous optimum, its picture and what printing it costs.
  const core::DesignSpace space = task.design_space();
  std::vector<double> grid_fractions(setup.envelope.size().count(), 0.0);
  for (std::size_t v = 0; v < space.voxels.size(); ++v) grid_fractions[space.voxels[v]] = summary.continuous_design[v];
  const auto order = setup.library.indices_by_stiffness();
  geometry::write_fraction_png(setup.envelope, grid_fractions, setup.library.at(order.front()).color,
                               setup.library.at(order.back()).color, dir / "continuous.png");
  if (space.levels == 2) {
    // The same optimum as a graded layout (its softest material graded towards its stiffest),
    // which `evovox export --format slices` dithers for a printer that mixes resins. (An ordered
    // library of more materials grades between neighbours, which one second material cannot say.)
    VoxelLayout graded = setup.envelope;
    for (std::size_t v : space.voxels) graded.materials()[v] = static_cast<MaterialIndex>(order.front());
    graded.set_library(std::make_shared<const MaterialLibrary>(setup.library));
    write_file_atomically(dir / "continuous_layout.json",
                          graded_layout_json_text(graded, Grading{static_cast<MaterialIndex>(order.back()), grid_fractions}));
  }
  const core::TaskDescription& d = task.description();
  const json reachability = reachability_report(task, summary, problem.warnings);
  const json& out_of_reach = reachability["modes_out_of_reach"];
  write_file_atomically(dir / "continuous.json",
                        json{{"source", summary.continuous_source},
                             {"loss", summary.best_continuous_loss},
                             {"objectives", core::named_values(d.objectives, summary.continuous_objectives)},
                             {"material_rule", "linear (penalty 1), filtered"},
                             {"from_material", setup.library.at(order.front()).name},
                             {"to_material", setup.library.at(order.back()).name},
                             {"grid", {setup.envelope.size().nx, setup.envelope.size().ny, setup.envelope.size().nz}},
                             {"fractions", grid_fractions}}
                                .dump(2) +
                            "\n");

  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  json run{{"method", method},
           {"optimizer", summary.algorithm},
           {"seed", settings.seed},
           {"starts", options.starts},
           {"budget", settings.budget},
           {"filter_radius", options.filter_radius},
           {"penalty", options.penalty},
           {"polish", std::string(core::name_of(options.polish))},
           {"polish_share", options.polish_share},
           {"threads", pool.workers()},
           {"evaluations", summary.solves + (hybrid_record.is_null() ? 0L : hybrid_record["neat_solves"].get<long>())},
           {"wall_seconds_this_session", seconds},
           {"gradient", summary.to_json()},
           {"reachability", reachability}};
  if (!hybrid_record.is_null()) run["hybrid"] = hybrid_record;
  write_file_atomically(dir / "summary.json", core::design_summary(task, summary.final_evaluation, run).dump(2) + "\n");
  warn_if_limits_broken(dir, reachability["limits"]);

  if (!settings.quiet) {
    std::printf("run %s (%s, %s, seed %ld): weighted squared error %.6g, %ld modal solves, %.1f s (%s)\n", dir.c_str(),
                method.c_str(), summary.algorithm.c_str(), static_cast<long>(settings.seed), summary.final_loss,
                run["evaluations"].get<long>(), seconds, std::string(gradient::to_string(summary.termination)).c_str());
    print_mode_table(setup.targets_hz, summary.final_evaluation, summary.continuous_objectives);
    std::printf("continuous optimum (%s): %.6g; printing it costs %.6g\n", summary.continuous_source.c_str(), summary.best_continuous_loss,
                summary.final_loss - summary.best_continuous_loss);
    if (!out_of_reach.empty()) {
      std::printf("out of reach (graded error above %s, at the continuous optimum found): modes %s\n",
                  format_percent(reachability["reach_tolerance"]).c_str(), out_of_reach.dump().c_str());
    }
    print_limits(reachability["limits"]);
    std::printf("layout: %s (picture %s); continuous optimum: %s, %s%s\n", (dir / "best_layout.json").c_str(),
                (dir / "best.png").c_str(), (dir / "continuous.json").c_str(), (dir / "continuous.png").c_str(),
                space.levels == 2 ? (", as a graded layout " + (dir / "continuous_layout.json").string()).c_str() : "");
  }
  return kExitSuccess;
}

}  // namespace evovox::cli
