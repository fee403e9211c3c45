// evovox tune: evolve a multi-material layout inside a fixed envelope whose lowest natural
// frequencies match a target profile (Cheney 2017, chapter 7), with CPPN-NEAT.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>


#include <nlohmann/json.hpp>

#include "commands.h"
#include "generation_loop.h"
#include "evovox/cppn/genome_io.h"
#include "evovox/fem/boundary_conditions.h"
#include "evovox/fem/modal_model.h"
#include "evovox/geometry/picture.h"
#include "evovox/geometry/vtu.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/optimize/cppn_evolution.h"
#include "evovox/optimize/direct_evolution.h"
#include "evovox/optimize/resonance_task.h"
#include "progress.h"
#include "run_inputs.h"
#include "tune_setup.h"

namespace evovox::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string format_percent(double relative) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3f%%", 100.0 * relative);
  return buffer;
}

void write_generations_csv(const fs::path& path, const std::vector<optimize::GenerationStats>& history, int modes) {
  std::ostringstream out;
  out << "generation,best_fitness,median_fitness,species,best_ever_fitness,evaluations,cache_hits";
  for (int i = 1; i <= modes; ++i) out << ",best_error_mode_" << i;
  // The best_error columns are the best-ever layout's; these are this generation's best one's.
  for (int i = 1; i <= modes; ++i) out << ",generation_best_error_mode_" << i;
  out << "\n";
  out.precision(10);
  for (const auto& s : history) {
    out << s.generation << "," << s.best_fitness << "," << s.median_fitness << "," << s.species << ","
        << s.best_ever_fitness << "," << s.evaluations << "," << s.cache_hits;
    for (int i = 0; i < modes; ++i) {
      out << ",";
      if (static_cast<std::size_t>(i) < s.best_ever_objectives.size()) out << s.best_ever_objectives[static_cast<std::size_t>(i)];
    }
    for (int i = 0; i < modes; ++i) {
      out << ",";
      if (static_cast<std::size_t>(i) < s.best_objectives.size()) out << s.best_objectives[static_cast<std::size_t>(i)];
    }
    out << "\n";
  }
  write_file_atomically(path, out.str());
}

json mode_table(const optimize::Evaluation& evaluation, const std::vector<double>& targets) {
  json modes = json::array();
  for (std::size_t i = 0; i < evaluation.objectives.size(); ++i) {
    modes.push_back({{"mode", i + 1},
                     {"target_hz", targets[i]},
                     {"achieved_hz", evaluation.measurements[i]},
                     {"relative_error", evaluation.objectives[i]}});
  }
  return modes;
}

// The tuning run's state for the progress display.
std::string tuning_status(const optimize::GenerationStats& s) {
  double worst = 0.0;
  for (double e : s.best_ever_objectives) worst = std::max(worst, std::abs(e));
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, "best fitness %.6g  worst-mode error %s  species %d  evaluations %ld",
                s.best_ever_fitness, format_percent(worst).c_str(), s.species, s.evaluations);
  return buffer;
}

int run_one(const TuneSettings& settings, const TuneProblem& problem, const fs::path& dir, bool resume) {
  const fs::path checkpoint_path = dir / "checkpoint.json";
  fs::create_directories(dir);
  if (!resume && fs::exists(checkpoint_path)) {
    throw InputError(dir.string() + ": already holds a run (checkpoint.json); continue it with --resume " + dir.string() +
                     " or choose another --out");
  }
  write_file_atomically(dir / "config.json", settings_to_json(settings).dump(2) + "\n");

  const VoxelLayout& envelope = problem.task->setup().envelope;
  if (!settings.envelope.empty()) envelope.save_file(dir / "envelope.json");  // the voxelised part, for reference
  std::unique_ptr<optimize::Evolution> run;
  if (settings.encoding == "direct") {
    run = std::make_unique<optimize::DirectEvolution>(problem.direct, problem.decoder, envelope.size(),
                                                      envelope.voxel_size_m(), *problem.task, settings.threads,
                                                      static_cast<std::uint64_t>(settings.seed));
  } else {
    run = std::make_unique<optimize::CppnEvolution>(problem.neat, problem.inputs, problem.decoder, envelope.size(),
                                                    envelope.voxel_size_m(), *problem.task, settings.threads,
                                                    static_cast<std::uint64_t>(settings.seed));
  }
  optimize::Evolution& evolution = *run;
  if (resume) restore_checkpoint(evolution, checkpoint_path, settings.quiet);
  const int modes = settings.modes;
  auto save = [&]() {
    write_file_atomically(checkpoint_path, evolution.checkpoint().dump() + "\n");
    write_generations_csv(dir / "generations.csv", evolution.history(), modes);
  };
  const double seconds = run_generations(evolution, settings.generations, settings.checkpoint_every,
                                         Progress(settings.generations, settings.quiet), tuning_status, save);

  const auto& best = evolution.best();
  if (!best) {
    std::fprintf(stderr, "evovox: no valid layout was found (every modal solve failed)\n");
    return kExitComputationFailed;
  }
  const std::vector<double>& targets = problem.task->setup().targets_hz;
  json best_doc;
  best_doc["generation"] = best->generation;
  best_doc["fitness"] = best->evaluation.fitness;
  best_doc["modes"] = mode_table(best->evaluation, targets);
  best_doc["genome"] = best->genome;
  best_doc["layout"] = json::parse(best->phenotype.to_json_text());
  write_file_atomically(dir / "best.json", best_doc.dump(2) + "\n");
  best->phenotype.save_file(dir / "best_layout.json");
  const optimize::ResonanceSetup& setup = problem.task->setup();
  geometry::write_layout_png(best->phenotype, setup.library, dir / "best.png");
  // The last generation's best layout, when this session evaluated that generation.
  if (const auto& last = evolution.generation_best(); last && last->generation == evolution.history().back().generation) {
    last->phenotype.save_file(dir / "final_layout.json");
    geometry::write_layout_png(last->phenotype, setup.library, dir / "final.png");
  }
  // The best layout's mode shapes, for the engineer's eye: pictures and a ParaView file.
  {
    // Exported shapes get the default (tight) tolerances, not the fitness's looser ones.
    fem::ModalOptions shape_options = setup.modal;
    shape_options.lanczos_tolerance = fem::ModalOptions{}.lanczos_tolerance;
    shape_options.residual_tolerance = fem::ModalOptions{}.residual_tolerance;
    fem::ModalModel model(setup.envelope, setup.library, setup.mesh, setup.conditions, shape_options);
    const fem::ModalResult modes = model.solve(best->phenotype);
    if (modes.ok()) {
      fs::create_directories(dir / "best_modes");
      std::vector<fs::path> stale;  // pictures of an earlier best (names carry frequencies)
      for (const auto& entry : fs::directory_iterator(dir / "best_modes")) {
        if (entry.path().extension() == ".png") stale.push_back(entry.path());
      }
      for (const fs::path& p : stale) fs::remove(p);
      geometry::write_mode_shape_pngs(model.mesh(), best->phenotype.materials(), setup.library, modes, dir / "best_modes");
      geometry::write_modes_vtu(model.mesh(), best->phenotype.materials(), setup.library, modes,
                                model.clamped_node_flags(), dir / "best.vtu");
    } else {
      std::fprintf(stderr, "evovox: warning: the best layout's mode shapes were not written (%s)\n", modes.message.c_str());
    }
  }
  if (const std::string dot = evolution.best_genome_dot(); !dot.empty()) {
    write_file_atomically(dir / "best_genome.dot", dot);
  }

  json summary;
  summary["seed"] = settings.seed;
  summary["generations"] = settings.generations;
  summary["population"] = settings.population;
  summary["selection"] = settings.selection;
  summary["encoding"] = settings.encoding;
  summary["best_fitness"] = best->evaluation.fitness;
  summary["best_generation"] = best->generation;
  summary["modes"] = mode_table(best->evaluation, targets);
  double mean_abs = 0.0, worst = 0.0;
  for (double e : best->evaluation.objectives) {
    mean_abs += std::abs(e) / static_cast<double>(best->evaluation.objectives.size());
    worst = std::max(worst, std::abs(e));
  }
  summary["mean_abs_relative_error"] = mean_abs;
  summary["max_abs_relative_error"] = worst;
  // The last generation's best layout: the seed's "resulting structure" of a run (7.3.5), which
  // differs from the best-ever one where nothing keeps that alive (the control treatment).
  if (const optimize::GenerationStats& last = evolution.history().back();
      last.best_objectives.size() == targets.size() && last.best_measurements.size() == targets.size()) {
    optimize::Evaluation final_best;
    final_best.objectives = last.best_objectives;
    final_best.measurements = last.best_measurements;
    summary["final_generation"] = {{"generation", last.generation},
                                   {"best_fitness", last.best_fitness},
                                   {"modes", mode_table(final_best, targets)}};
  }
  summary["evaluations"] = evolution.history().back().evaluations;
  summary["cache_hits"] = evolution.history().back().cache_hits;
  summary["threads"] = evolution.threads();
  summary["wall_seconds_this_session"] = seconds;
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");

  if (!settings.quiet) {
    std::printf("run %s (seed %ld): best fitness %.6g at generation %d, %ld modal solves, %ld cache hits, %.1f s\n",
                dir.c_str(), static_cast<long>(settings.seed), best->evaluation.fitness, best->generation,
                evolution.history().back().evaluations, evolution.history().back().cache_hits, seconds);
    std::printf("%4s  %14s  %14s  %10s\n", "mode", "target (Hz)", "achieved (Hz)", "error");
    for (std::size_t i = 0; i < best->evaluation.objectives.size(); ++i) {
      std::printf("%4zu  %14.3f  %14.3f  %10s\n", i + 1, targets[i], best->evaluation.measurements[i],
                  format_percent(best->evaluation.objectives[i]).c_str());
    }
    std::printf("layout picture: %s; mode shapes: %s, %s\n", (dir / "best.png").c_str(),
                (dir / "best_modes").c_str(), (dir / "best.vtu").c_str());
  }
  return kExitSuccess;
}

int run_tune(TuneSettings settings, const CLI::App& command) {
  bool resume = false;
  if (!settings.resume_dir.empty()) {
    const fs::path config = fs::path(settings.resume_dir) / "config.json";
    if (!fs::exists(config)) throw InputError(config.string() + ": no run to resume here (config.json missing)");
    TuneSettings saved = settings_from_json_file(config, TuneSettings{});
    // Only how the run is shown and executed may change on resume; everything that shapes the
    // result comes from the saved configuration.
    saved.quiet = settings.quiet;
    saved.threads = settings.threads;  // thread count never changes results
    // A finished run may be extended: the result equals one run for the larger count.
    if (command.count("--generations") > 0) saved.generations = settings.generations;
    saved.resume_dir = settings.resume_dir;
    saved.out = settings.resume_dir;
    saved.runs = 1;
    settings = saved;
    resume = true;
  } else {
    apply_config_file(settings, command);
  }
  validate(settings);
  const TuneProblem problem = build_problem(settings);
  for (const std::string& warning : problem.warnings) std::fprintf(stderr, "evovox: warning: %s\n", warning.c_str());
  int status = kExitSuccess;
  for (int r = 0; r < settings.runs; ++r) {
    TuneSettings run = settings;
    run.seed = settings.seed + r;
    run.runs = 1;
    const fs::path dir = settings.runs > 1 ? fs::path(settings.out) / ("seed-" + std::to_string(run.seed)) : fs::path(settings.out);
    run.out = dir.string();
    status = std::max(status, run_one(run, problem, dir, resume));
  }
  return status;
}

}  // namespace

Action register_tune_command(CLI::App& app) {
  auto settings = std::make_shared<TuneSettings>();
  CLI::App* cmd = app.add_subcommand("tune", "Evolve a layout whose natural frequencies match target frequencies");
  add_problem_options(*cmd, *settings);
  cmd->add_option("--generations", settings->generations, "Generations")->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd->add_option("--population", settings->population, "Population size")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--seed", settings->seed, "Random seed of the evolution")->capture_default_str();
  cmd->add_option("--runs", settings->runs, "Independent runs with consecutive seeds (out/seed-N each)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_option("--selection", settings->selection,
                  "fitness (NEAT) or random (the seed's control treatment: parents drawn at random)")
      ->check(CLI::IsMember({"fitness", "random"}))
      ->capture_default_str();
  cmd->add_option("--encoding", settings->encoding,
                  "cppn (CPPN-NEAT) or direct (one gene per voxel, a genetic algorithm: the baseline of chapter 2)")
      ->check(CLI::IsMember({"cppn", "direct"}))
      ->capture_default_str();
  cmd->add_option("--threads", settings->threads, "Evaluation threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
  cmd->add_option("--checkpoint-every", settings->checkpoint_every, "Write checkpoint.json every K generations")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--out", settings->out, "Run directory")->capture_default_str();
  cmd->add_option("--config", settings->config_file,
                  "JSON or TOML (*.toml) file with any of these settings (the command line wins)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--resume", settings->resume_dir, "Continue the run in this directory from its last checkpoint")
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--quiet", settings->quiet, "No progress output");
  return [settings, cmd]() { return run_tune(*settings, *cmd); };
}

}  // namespace evovox::cli
