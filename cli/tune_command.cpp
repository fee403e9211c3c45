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
#include "number_checks.h"
#include "evovox/cluster/job.h"
#include "evovox/cluster/run_queue.h"
#include "generation_loop.h"
#include "evovox/cppn/genome_io.h"
#include "evovox/fem/boundary_conditions.h"
#include "evovox/fem/modal_model.h"
#include "evovox/geometry/picture.h"
#include "evovox/geometry/vtu.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/input_error.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/core/run_files.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/engines/direct_evolution.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/resonance/resonance_task.h"
#include "option_use.h"
#include "progress.h"
#include "run_inputs.h"
#include "shared_run.h"
#include "enum_option.h"
#include "evovox/runs/tune_settings.h"
#include "tune_options.h"
#include "tune_runs.h"

namespace evovox::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The tuning run's state for the progress display.
std::string tuning_status(const core::GenerationStats& s) {
  double worst = 0.0;
  for (double e : s.best_ever_objectives) worst = std::max(worst, std::abs(e));
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, "best fitness %.6g  worst-mode error %s  species %d  evaluations %ld",
                s.best_ever_fitness, format_percent(worst).c_str(), s.species, s.evaluations);
  return buffer;
}

int run_one(const runs::TuneSettings& settings, const runs::TuneProblem& problem, const fs::path& dir, bool resume,
            core::RemoteWorkers* remote = nullptr) {
  const runs::RunDirectory directory(dir, resume);  // locked until the run returns
  const fs::path checkpoint_path = directory.checkpoint();
  const VoxelLayout& envelope = problem.task->setup().envelope;
  core::EvaluationPool pool(*problem.task, settings.threads);
  pool.set_remote_workers(remote);
  std::unique_ptr<core::Evolution> run;
  if (settings.encoding == engines::Encoding::kDirect) {
    run = std::make_unique<engines::DirectEvolution>(problem.direct, problem.decoder, envelope.size(),
                                                      envelope.voxel_size_m(), pool, static_cast<std::uint64_t>(settings.seed));
  } else {
    auto cppn = std::make_unique<engines::CppnEvolution>(problem.neat, problem.inputs, problem.decoder, envelope.size(),
                                                         envelope.voxel_size_m(), pool, static_cast<std::uint64_t>(settings.seed));
    cppn->set_objectives_of(problem.task->description());  // for --selection pareto
    run = std::move(cppn);
  }
  core::Evolution& evolution = *run;
  if (resume) restore_checkpoint(evolution, problem.task->description(), checkpoint_path, settings.quiet);
  refuse_fewer_generations(evolution, settings.generations, checkpoint_path);
  record_run_config(dir, settings, problem.task->setup());
  auto save = [&]() {
    write_file_atomically(checkpoint_path, evolution.checkpoint().dump() + "\n");
    write_file_atomically(dir / "generations.csv", core::generations_csv(problem.task->description(), evolution.history()));
  };
  const double seconds = run_generations(evolution, settings.generations, settings.checkpoint_every,
                                         Progress(settings.generations, settings.quiet), tuning_status, save);

  const auto& best = evolution.best();
  if (!best) {
    const std::string origin = settings_origin(settings).empty() ? dir.string() : settings_origin(settings);
    std::fprintf(stderr, "evovox: %s: no valid layout was found (every modal solve failed or broke a limit)\n",
                 origin.c_str());
    return kExitComputationFailed;
  }
  const resonance::ResonanceSetup& setup = problem.task->setup();
  // Saved layouts record their library, so that every command reads them without --materials.
  const auto library = std::make_shared<const MaterialLibrary>(setup.library);
  json best_doc = core::best_record(*problem.task, *best);
  {
    VoxelLayout best_layout = best->phenotype;
    best_layout.set_library(library);
    best_doc["layout"] = json::parse(best_layout.to_json_text());
  }
  write_file_atomically(dir / "best.json", best_doc.dump(2) + "\n");
  write_layout_files(dir, setup, best->phenotype);
  // The last generation's best layout, when this session evaluated that generation.
  if (const auto& last = evolution.generation_best(); last && last->generation == evolution.history().back().generation) {
    VoxelLayout final_layout = last->phenotype;
    final_layout.set_library(library);
    final_layout.save_file(dir / "final_layout.json");
    geometry::write_layout_png(last->phenotype, setup.library, dir / "final.png");
  }
  if (const std::string dot = evolution.best_genome_dot(); !dot.empty()) {
    write_file_atomically(dir / "best_genome.dot", dot);
  }

  const json limits = problem.task->limits_report(best->phenotype);
  json summary = core::run_summary(
      *problem.task, evolution,
      {settings.seed, settings.generations, settings.population, std::string(core::name_of(settings.selection)),
       std::string(core::name_of(settings.encoding)), pool.workers(), seconds});
  summary["limits"] = limits;
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  warn_if_limits_broken(dir, limits);

  if (!settings.quiet) {
    std::printf("run %s (seed %ld): best fitness %.6g at generation %d, %ld modal solves, %ld cache hits, %.1f s\n",
                dir.c_str(), static_cast<long>(settings.seed), best->evaluation.fitness, best->generation,
                evolution.history().back().evaluations, evolution.history().back().cache_hits, seconds);
    print_mode_table(problem.task->setup().targets_hz, best->evaluation);
    print_limits(limits);
    std::printf("layout picture: %s; mode shapes: %s, %s\n", (dir / "best.png").c_str(),
                (dir / "best_modes").c_str(), (dir / "best.vtu").c_str());
  }
  return kExitSuccess;
}

// An option of another method than the run's would be ignored without a word: refused.
void refuse_options_of_other_methods(runs::TuneMethod method, const CLI::App& command) {
  using M = runs::TuneMethod;
  const std::string run = ", and this run's --method is " + std::string(core::name_of(method));
  const bool gradient_only = method == M::kGradient || method == M::kLeastSquares;
  refuse_if_given(command, {"--optimizer", "--starts", "--budget", "--filter-radius", "--penalty", "--polish", "--polish-share"},
                  method == M::kEvolution, "applies to the gradient methods (--method gradient, hybrid or lsq)" + run);
  refuse_if_given(command, {"--hybrid-share"}, method != M::kHybrid, "applies to --method hybrid" + run);
  refuse_if_given(command, {"--generations", "--population", "--selection", "--survival-fraction", "--encoding"}, gradient_only,
                  "applies to CPPN-NEAT (--method evolution, and the first part of hybrid)" + run);
  refuse_if_given(command, {"--decoder", "--inputs"}, gradient_only,
                  "sets how CPPN-NEAT's networks make layouts (--method evolution, and the first part of hybrid); the "
                  "gradient methods design every voxel's material directly" + run);
  refuse_if_given(command, {"--checkpoint-every"}, gradient_only,
                  "applies to CPPN-NEAT's generations (a gradient run checkpoints after every start)" + run);
  refuse_if_given(command, {"--optimizer"}, method == M::kLeastSquares,
                  "applies to --method gradient and hybrid (lsq is Ceres)" + run);
}

int run_tune(runs::TuneSettings settings, Distribution distribution, const CLI::App& command) {
  const bool resume = settings_for_run(runs::tune_settings_table(), settings, command);
  refuse_options_of_other_methods(settings.method, command);
  refuse_if_given(command, {"--inputs"}, settings.encoding == engines::Encoding::kDirect,
                  "are the CPPN's inputs, and --encoding direct has no CPPN (one gene per voxel)");
  refuse_unused_problem_options(settings, command);
  if (resume) settings.runs = 1;  // a resumed directory holds one run
  const runs::TuneProblem problem =
      with_settings_origin(settings_origin(settings), [&]() { return runs::build_problem(settings); });
  settings.materials = problem.materials_setting;  // config.json names the library used
  print_warnings(problem);
  const bool evolves = settings.method == runs::TuneMethod::kEvolution;
  // Run r of --runs K: its seed and directory (out/seed-N; out itself for one run).
  const auto run_settings = [&](int r) {
    runs::TuneSettings run = settings;
    run.seed = settings.seed + r;
    run.runs = 1;
    run.out = settings.runs > 1 ? (fs::path(settings.out) / ("seed-" + std::to_string(run.seed))).string() : settings.out;
    return run;
  };
  const auto run_in = [&](const runs::TuneSettings& run, runs::RankWorkers* remote) {
    return evolves ? run_one(run, problem, fs::path(run.out), resume, remote)
                   : run_design(run, problem, fs::path(run.out), resume, remote);
  };
  const cluster::Job& job = *cluster::Job::current();
  if (shares_evaluations(distribution, job, settings.runs)) {
    // Each run in turn across every rank: rank 0 runs the engine, the others evaluate what its
    // pool sends them (and a gradient run's starts, with a design of the same task).
    std::unique_ptr<core::EvaluationPool> start_pool;
    std::unique_ptr<gradient::GradientDesign> starts;
    runs::StartServer serve_start;
    if (!evolves && job.rank() != 0) {
      start_pool = std::make_unique<core::EvaluationPool>(*problem.task, 1);
      starts = std::make_unique<gradient::GradientDesign>(*problem.task, *start_pool, problem.gradient);
      serve_start = [&](const std::string& request) { return starts->serve_start(request); };
    }
    int status = kExitSuccess;
    for (int r = 0; r < settings.runs; ++r) {
      const runs::TuneSettings run = run_settings(r);
      status = std::max(status, run_sharing_evaluations(
                                    job, *problem.task, settings.threads, settings.quiet,
                                    [&](runs::RankWorkers* remote) { return run_in(run, remote); }, serve_start));
    }
    return status;
  }
  // Whole runs, handed out one at a time to whichever process is free (one process: in order);
  // each writes only out/seed-N, so the directory is the same whoever ran what.
  int status = kExitSuccess;
  {
    cluster::RunQueue queue(job, settings.runs);
    while (const std::optional<int> r = queue.next()) {
      const runs::TuneSettings run = run_settings(*r);
      // Across ranks an error ends this run only: every rank must reach the queue's end.
      status = std::max(status, job.distributed() ? run_catching_errors([&]() { return run_in(run, nullptr); })
                                                  : run_in(run, nullptr));
    }
  }
  return job.combined_status(status);
}

}  // namespace

Action register_tune_command(CLI::App& app) {
  auto settings = std::make_shared<runs::TuneSettings>();
  auto distribution = std::make_shared<Distribution>(Distribution::kAuto);
  CLI::App* cmd = app.add_subcommand("tune", "Design a layout whose natural frequencies match target frequencies (CPPN-NEAT, or --method gradient, hybrid, lsq)");
  add_problem_options(*cmd, *settings);
  cmd->add_option("--generations", settings->generations, "Generations")->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd->add_option("--population", settings->population, "Population size")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_option("--seed", settings->seed, "Random seed of the evolution")->capture_default_str();
  cmd->add_option("--runs", settings->runs, "Independent runs with consecutive seeds (out/seed-N each)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  add_distribute_option(*cmd, *distribution);
  add_enum_option(*cmd, "--selection", settings->selection,
                  "fitness: NEAT; random: the seed's control treatment, parents drawn at random; pareto: multi-objective "
                  "NEAT (chapter 3) on the task's objectives, ties on a front to the fitness");
  cmd->add_option("--survival-fraction", settings->survival_fraction,
                  "CPPN-NEAT: the best share of each species that may be parents (NEAT's survival threshold; "
                  "neat-python's is 0.2); 1: every member")
      ->capture_default_str();
  add_enum_option(*cmd, "--encoding", settings->encoding,
                  "cppn: CPPN-NEAT; direct: one gene per voxel, a genetic algorithm (the baseline of chapter 2)");
  add_enum_option(*cmd, "--method", settings->method,
                  "evolution: the --encoding's engine; gradient: continuous materials, --optimizer, projection and a "
                  "discrete polish; hybrid: CPPN-NEAT for --hybrid-share of the budget, then gradient; lsq: Ceres least "
                  "squares instead of --optimizer");
  add_enum_option(*cmd, "--optimizer", settings->optimizer, "NLopt algorithm of the gradient methods (lsq: Ceres)");
  cmd->add_option("--starts", settings->starts, "Gradient methods: independent starts")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  cmd->add_option("--budget", settings->budget, "Gradient methods: modal solves for the whole run")
      ->check(CLI::Range(10L, 100000000L))
      ->capture_default_str();
  cmd->add_option("--filter-radius", settings->filter_radius, "Gradient methods: density filter radius (voxels; <= 1 none)")
      ->check(CLI::Range(0.0, 20.0))
      ->capture_default_str();
  cmd->add_option("--penalty", settings->penalty, "Gradient methods: SIMP exponent of the continuation")
      ->check(CLI::Range(1.0, 10.0))
      ->capture_default_str();
  add_enum_option(*cmd, "--polish", settings->polish,
                  "Gradient methods: the discrete polish's moves; single: one voxel at a time, ranked by the gradient; "
                  "pairs: then, when the budget has a solve for every voxel left, every single change exactly and pairs "
                  "of them ranked by their combined effect on each mode");
  cmd->add_option("--polish-share", settings->polish_share,
                  "Gradient methods: share of the budget kept for the discrete polish (it also gets what the starts "
                  "leave)")
      ->check(CLI::Range(0.0, 0.75))
      ->capture_default_str();
  cmd->add_option("--hybrid-share", settings->hybrid_share, "Hybrid: share of the budget for CPPN-NEAT")
      ->check(CLI::Range(0.01, 0.99))
      ->capture_default_str();
  cmd->add_option("--threads", settings->threads, "Evaluation threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
  cmd->add_option("--max-memory", settings->max_memory_gib,
                  "Memory (GiB) all threads' models may take, estimated before anything is allocated (0 = the machine's)")
      ->check(kNonNegative)
      ->capture_default_str();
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
  return [settings, distribution, cmd]() { return run_tune(*settings, *distribution, *cmd); };
}

}  // namespace evovox::cli
