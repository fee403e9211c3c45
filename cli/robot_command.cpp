// evovox robot: evolve soft robots that walk (Cheney 2017, chapter 2) with the same engines as
// tuning, the soft-body simulator as the evaluator.
// evovox simulate: simulate one robot and report how far it went.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "number_checks.h"
#include "option_use.h"
#include "recorded_robot.h"
#include "evovox/cluster/job.h"
#include "evovox/cluster/run_queue.h"
#include "generation_loop.h"
#include "progress.h"
#include "enum_option.h"
#include "evovox/runs/robot_settings.h"
#include "evovox/runs/run_directory.h"
#include "run_inputs.h"
#include "shared_run.h"
#include "evovox/cppn/inputs.h"
#include "evovox/geometry/picture.h"
#include "evovox/materials/atomic_file.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"
#include "evovox/materials/vxa.h"
#include "evovox/core/evaluation_pool.h"
#include "evovox/core/run_files.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/engines/direct_evolution.h"
#include "evovox/engines/es_evolution.h"
#include "evovox/cage/cage_task.h"
#include "electro_files.h"
#include "evovox/locomotion/ensemble.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/locomotion/step_check.h"
#include "evovox/locomotion/step_convergence.h"
#include "evovox/softbody/vxa_physics.h"

namespace evovox::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void write_trajectory_csv(const fs::path& path, const locomotion::Recording& rec) {
  std::ostringstream out;
  out << "time_s,com_x_m,com_y_m,com_z_m,kinetic_energy_j,potential_energy_j,total_energy_j\n";
  out.precision(10);
  for (const auto& s : rec.trajectory) {
    out << s.time_s << "," << s.centre_of_mass_m[0] << "," << s.centre_of_mass_m[1] << "," << s.centre_of_mass_m[2] << ","
        << s.kinetic_energy_j << "," << s.potential_energy_j << "," << s.kinetic_energy_j + s.potential_energy_j << "\n";
  }
  write_file_atomically(path, out.str());
}

// Frames per second of the best robot's recorded gait (best_frames.csv): enough for a smooth
// replay in the browser, small enough for a 10^3 robot (about 5 MB for 3 s).
constexpr double kReplayFrameRateHz = 30.0;

void write_frames_csv(const fs::path& path, const softbody::FrameRecording& rec) {
  std::ostringstream out;
  out << "frame,time_s,voxel,grid_x,grid_y,grid_z,x_m,y_m,z_m\n";
  out.precision(10);
  for (std::size_t f = 0; f < rec.frames.size(); ++f)
    for (std::size_t v = 0; v < rec.frames[f].size(); ++v) {
      const auto& g = rec.voxel_grid_coordinates[v];
      const auto& p = rec.frames[f][v];
      out << f << "," << rec.frame_times_s[f] << "," << v << "," << g[0] << "," << g[1] << "," << g[2] << "," << p[0] << ","
          << p[1] << "," << p[2] << "\n";
    }
  write_file_atomically(path, out.str());
}

// The first line of every simulation's report, whichever task scored the robot.
void print_status(softbody::SimulationStatus status, const std::string& message) {
  std::printf("status: %s (%s)\n", std::string(softbody::to_string(status)).c_str(), message.c_str());
}

void print_result(const locomotion::LocomotionResult& r) {
  print_status(r.status, r.message);
  std::printf("robot: %zu voxels, %zu actuated, %zu links; time step %.3g s, %ld steps, %.3f s simulated\n", r.voxels,
              r.actuated_voxels, r.links, r.time_step_s, r.steps, r.simulated_time_s);
  std::printf("settled centre of mass: (%.6f, %.6f, %.6f) m\n", r.start_m[0], r.start_m[1], r.start_m[2]);
  std::printf("displacement: %.4f voxel lengths (centre of mass from (%.4f, %.4f) m to (%.4f, %.4f) m); fitness %.4f\n",
              r.displacement_voxels, r.start_m[0], r.start_m[1], r.end_m[0], r.end_m[1], r.fitness);
}

json ensemble_json(const locomotion::EnsembleSummary& e, double jitter_m_per_s) {
  return json{{"members", e.members.size()},
              {"velocity_jitter_m_per_s", jitter_m_per_s},
              {"displacements_voxels", e.displacements_voxels},
              {"mean_voxels", e.mean_voxels},
              {"mean_ci_95_voxels", {e.mean_ci_low_voxels, e.mean_ci_high_voxels}},
              {"standard_deviation_voxels", e.standard_deviation_voxels},
              {"relative_spread", e.relative_spread},
              {"median_voxels", e.median_voxels},
              {"median_ci_95_voxels", {e.median_ci.low, e.median_ci.high}},
              {"min_voxels", e.min_voxels},
              {"max_voxels", e.max_voxels},
              {"diverged", e.diverged},
              {"invalid", e.invalid}};
}

void print_ensemble(const locomotion::EnsembleSummary& e, double jitter_m_per_s) {
  std::printf("ensemble: %zu runs nudged by up to %.3g m/s per voxel", e.members.size(), jitter_m_per_s);
  if (e.diverged > 0 || e.invalid > 0) std::printf(" (%d diverged, %d invalid, left out)", e.diverged, e.invalid);
  std::printf("\n");
  if (e.displacements_voxels.empty()) return;
  std::printf("  displacement: mean %.4f [%.4f, %.4f] voxel lengths, sd %.4f (%.2f %% of the mean), median %.4f "
              "[%.4f, %.4f], range %.4f .. %.4f\n",
              e.mean_voxels, e.mean_ci_low_voxels, e.mean_ci_high_voxels, e.standard_deviation_voxels,
              100.0 * e.relative_spread, e.median_voxels, e.median_ci.low, e.median_ci.high, e.min_voxels,
              e.max_voxels);
  // Below 1 % the gait is stable to nudges and one run is a measurement; above, it is a sample.
  if (e.relative_spread >= 0.01) {
    std::printf("  unstable gait: one run's displacement is a sample of this distribution; compare robots or time steps "
                "by their ensembles\n");
  }
}

json step_convergence_json(const locomotion::StepConvergence& c, const locomotion::StepConvergenceOptions& o) {
  json trials = json::array();
  for (const locomotion::StepTrial& t : c.trials) {
    json trial{{"time_step_s", t.time_step_s},
               {"displacement_voxels", t.displacement_voxels},
               {"status", std::string(softbody::to_string(t.status))},
               {"valid_robot", t.valid_robot},
               {"compared_voxels", t.compared_voxels},
               {"change_on_halving", t.change_on_halving}};
    if (o.ensemble) {
      trial["ensemble_mean_voxels"] = t.ensemble_mean_voxels;
      trial["ensemble_standard_error_voxels"] = t.ensemble_standard_error_voxels;
      trial["ensemble_relative_spread"] = t.ensemble_relative_spread;
      trial["change_standard_error"] = t.change_standard_error;
    }
    trials.push_back(trial);
  }
  return json{{"tolerance", o.tolerance},         {"agreeing_halvings", o.agreeing_halvings},
              {"max_halvings", o.max_halvings},   {"converged", c.converged},
              {"compared", o.ensemble ? "ensemble mean" : "single run"},
              {"time_step_s", c.chosen_time_step_s()}, {"chosen_trial", c.chosen},
              {"displacement_voxels", c.result.displacement_voxels},
              {"message", c.message},
              {"trials", trials}};
}

void print_step_convergence(const locomotion::StepConvergence& c, bool ensemble) {
  std::printf("time-step search:\n");
  for (std::size_t i = 0; i < c.trials.size(); ++i) {
    const locomotion::StepTrial& t = c.trials[i];
    std::printf("  %s step %.4g s: %.4f voxel lengths", i == c.chosen && c.converged ? "*" : " ", t.time_step_s,
                t.displacement_voxels);
    if (ensemble) {
      std::printf("; ensemble mean %.4f +- %.4f (95 %%), spread %.2f %%", t.ensemble_mean_voxels,
                  1.96 * t.ensemble_standard_error_voxels, 100.0 * t.ensemble_relative_spread);
    }
    if (i + 1 < c.trials.size()) {
      std::printf(", %.2f %%", 100.0 * t.change_on_halving);
      if (ensemble) std::printf(" +- %.2f %%", 196.0 * t.change_standard_error);
      std::printf(" from its half");
    }
    std::printf("\n");
  }
  std::printf("  %s\n", c.message.c_str());
}

int run_one_robot(const runs::RobotSettings& settings, const runs::RobotProblem& problem, bool resume,
                  core::RemoteWorkers* remote = nullptr);

// An option of another task than the one simulated would be ignored without a word: refused.
void refuse_options_of_other_tasks(const std::string& task, const CLI::App& command) {
  const std::string not_this = ", not --task " + task;
  const bool electro = task == "electro", caged = task == "cage-reach" || task == "cage-move";
  refuse_if_given(command, {"--pacemaker", "--drive", "--pacemaker-rate", "--evaluation-time", "--first-stroke"}, !electro,
                  "applies to --task electro" + not_this);
  refuse_if_given(command, {"--cage", "--aperture"}, !caged, "applies to the cage tasks (--task cage-reach or cage-move)" + not_this);
  // Chapter 4's muscles contract when their cells fire, not at a driving frequency.
  refuse_if_given(command, {"--frequency"}, electro,
                  "applies to robots whose muscles are driven at a frequency (locomotion and the cage tasks)" + not_this);
  refuse_if_given(command, {"--cycles"}, electro,
                  "counts the cycles of a driving frequency (locomotion and the cage tasks); --task electro runs for "
                  "--evaluation-time" + not_this);
}

int run_robot(runs::RobotSettings settings, Distribution distribution, const CLI::App& command) {
  const bool resume = settings_for_run(runs::robot_settings_table(), settings, command);
  refuse_options_of_other_tasks(settings.task, command);
  refuse_if_given(command, {"--penalty"}, settings.task != "locomotion",
                  "divides a walking robot's displacement (--task locomotion); the cage and electro tasks score "
                  "without it, not --task " + settings.task);
  refuse_if_given(command, {"--step-tolerance"}, settings.task != "locomotion",
                  "checks a walking robot's displacement at half the step (--task locomotion), not --task " + settings.task);
  if (resume) settings.runs = 1;  // a resumed directory holds one run
  // A resumed run continues as it was made, settings newer than it included.
  if (resume) runs::keep_saved_run_semantics(settings, read_json_file(fs::path(settings.resume_dir) / "config.json"));
  // config.json records what the run used: the task's defaults for what was left unset.
  settings = settings.task_defaults();
  const runs::RobotProblem problem =
      with_settings_origin(settings_origin(settings), [&]() { return runs::build_problem(settings); });
  // Run r of --runs K: its seed and directory (out/seed-N; out itself for one run).
  const auto run_settings = [&](int r) {
    runs::RobotSettings run = settings;
    run.seed = settings.seed + r;
    run.runs = 1;
    if (settings.runs > 1) run.out = (fs::path(settings.out) / ("seed-" + std::to_string(run.seed))).string();
    return run;
  };
  const cluster::Job& job = *cluster::Job::current();
  if (!job.distributed() && settings.runs == 1) return run_one_robot(settings, problem, resume);
  if (shares_evaluations(distribution, job, settings.runs)) {
    // Each run in turn across every rank: rank 0 evolves, the others simulate what its pool sends.
    int status = kExitSuccess;
    for (int r = 0; r < settings.runs; ++r) {
      const runs::RobotSettings run = run_settings(r);
      status = std::max(status, run_sharing_evaluations(job, *problem.task, settings.threads, settings.quiet,
                                                        [&](runs::RankWorkers* remote) {
                                                          return run_one_robot(run, problem, resume, remote);
                                                        }));
    }
    return status;
  }
  // Whole runs, as tune: handed out to whichever process is free, each in out/seed-N.
  int status = kExitSuccess;
  {
    cluster::RunQueue queue(job, settings.runs);
    while (const std::optional<int> r = queue.next()) {
      status = std::max(status, run_catching_errors([&]() { return run_one_robot(run_settings(*r), problem, resume); }));
    }
  }
  return job.combined_status(status);
}

int run_one_robot(const runs::RobotSettings& settings, const runs::RobotProblem& problem, bool resume,
                  core::RemoteWorkers* remote) {
  const GridSize grid = problem.grid;
  const MaterialLibrary& library = problem.library;
  const locomotion::LocomotionOptions& options = problem.options;
  const cppn::DecoderSpec& decoder = problem.decoder;
  const core::Task& task = *problem.task;

  const fs::path dir = settings.out;
  const runs::RunDirectory directory(dir, resume);  // locked until the run returns
  const fs::path checkpoint_path = directory.checkpoint();

  core::EvaluationPool pool(task, settings.threads);
  pool.set_remote_workers(remote);
  std::unique_ptr<core::Evolution> run;
  if (settings.engine == "es") {
    engines::EsOptions es;
    es.parents = settings.population_size() / 2;
    es.offspring = settings.population_size() / 2;
    es.plus = !settings.comma;
    es.protection = settings.protect;
    es.change_threshold = settings.change_threshold;
    es.frozen = settings.freeze;
    // Robots the rules refuse never enter the population (6.2.3).
    const softbody::RobotRules rules = options.rules;
    auto accept = [&library, rules](const VoxelLayout& robot) { return softbody::build_robot(robot, library, rules).valid; };
    cppn::ControlDecoderSpec control;
    control.kind = settings.controller;
    run = std::make_unique<engines::EsEvolution>(es, cppn::chapter2_inputs(), decoder, control, grid,
                                                 settings.voxel_size(), pool, static_cast<std::uint64_t>(settings.seed),
                                                 accept);
  } else if (settings.encoding == engines::Encoding::kDirect) {
    engines::DirectOptions direct;
    direct.population_size = settings.population_size();
    direct.selection = settings.selection;
    run = std::make_unique<engines::DirectEvolution>(direct, decoder, grid, settings.voxel_size(), pool,
                                                      static_cast<std::uint64_t>(settings.seed));
  } else {
    engines::NeatOptions neat;
    neat.population_size = settings.population_size();
    neat.selection = settings.selection;
    neat.survival_fraction = settings.survival_fraction;
    auto cppn = std::make_unique<engines::CppnEvolution>(neat, cppn::chapter2_inputs(), decoder, grid, settings.voxel_size(),
                                                         pool, static_cast<std::uint64_t>(settings.seed));
    cppn->set_objectives_of(task.description());  // for --selection pareto
    run = std::move(cppn);
  }
  core::Evolution& evolution = *run;
  if (resume) restore_checkpoint(evolution, task.description(), checkpoint_path, settings.quiet);
  refuse_fewer_generations(evolution, settings.generations, checkpoint_path);
  // Written once the checkpoint was accepted: a refused resume leaves the directory as it was.
  write_file_atomically(dir / "config.json", runs::robot_settings_table().to_json(settings).dump(2) + "\n");
  const auto save = [&]() {
    write_file_atomically(checkpoint_path, evolution.checkpoint().dump() + "\n");
    write_file_atomically(dir / "generations.csv", core::generations_csv(task.description(), evolution.history()));
    // Engine es: how old the best robot's body was each generation (chapter 5's early convergence)
    // and the generations since the best ever improved (6.3.2's stagnation).
    if (const auto* es = dynamic_cast<const engines::EsEvolution*>(&evolution)) {
      std::ostringstream ages;
      ages << "generation,best_body_age,generations_since_improvement\n";
      int last_improvement = 0;
      for (std::size_t g = 0; g < es->best_body_age().size() && g < evolution.history().size(); ++g) {
        if (g > 0 && evolution.history()[g].best_ever_fitness > evolution.history()[g - 1].best_ever_fitness) {
          last_improvement = static_cast<int>(g);
        }
        ages << g << "," << es->best_body_age()[g] << "," << static_cast<int>(g) - last_improvement << "\n";
      }
      write_file_atomically(dir / "ages.csv", ages.str());
    }
  };
  // The progress line in the task's own terms (displacement in voxel lengths, voxels outside).
  const core::Quantity& measure = task.description().objectives.front();
  const std::string measured = measure.label + (measure.unit == "1" ? "" : " (" + measure.unit + ")");
  const auto status = [&measured](const core::GenerationStats& g) {
    char text[200];
    std::snprintf(text, sizeof text, "best ever %.4f  generation best %.4f  median %.4f  species %d  [%s]",
                  g.best_ever_fitness, g.best_fitness, g.median_fitness, g.species, measured.c_str());
    return std::string(text);
  };
  const double seconds = run_generations(evolution, settings.generations, settings.checkpoint_every,
                                         Progress(settings.generations, settings.quiet), status, save);
  const auto& best = evolution.best();
  if (!best) {
    // Name where the settings came from: it is they that admit no valid robot.
    const std::string origin = settings_origin(settings).empty() ? dir.string() : settings_origin(settings);
    std::fprintf(stderr,
                 "evovox: %s: no valid robot was found (every robot was refused by the fill and muscle rules or its "
                 "simulation diverged; check the voxel size, materials and physics settings)\n",
                 origin.c_str());
    return kExitComputationFailed;
  }
  softbody::RobotBody body = problem.electro
                                 ? electro::build_electro_robot(best->phenotype, library, problem.electro->options())
                                 : softbody::build_robot(best->phenotype, library, options.rules);
  body.body.set_library(std::make_shared<const MaterialLibrary>(library));  // read back without --materials
  // A robot of engine es carries its controller (open or closed loop).
  body.body.set_control(best->phenotype.control());
  body.body.set_closed_loop(best->phenotype.closed_loop());
  // With how the run simulated it, so that `evovox simulate best_robot.json` measures what it measured.
  write_file_atomically(dir / "best_robot.json",
                        body.body.to_json_text_with({{"simulation", runs::simulation_record(settings).dump()}}));
  geometry::write_layout_png(body.body, library, dir / "best.png");
  // The best robot again: walking robots recorded (trajectory, VoxCad file); caged ones scored.
  locomotion::LocomotionResult result;
  std::optional<locomotion::StepCheck> step_check;
  // The best robot's step search (simulate --converge's, at the run's --step-tolerance or 2 %):
  // selection rewards what the run's step gives, so the run quotes its best robot's distance
  // also at a step where halving no longer changes it, or says that it found none.
  locomotion::StepConvergenceOptions search;
  search.tolerance = options.step_tolerance.value_or(search.tolerance);
  std::optional<locomotion::StepConvergence> convergence;
  std::optional<cage::CageResult> caged;
  std::optional<electro::ElectroResult> electrical;
  if (problem.electro) {
    electrical = write_electro_files(dir, best->phenotype, library, problem.electro->options());
  } else if (problem.locomotion) {
    locomotion::Recording rec;
    rec.frame_interval_s = 1.0 / kReplayFrameRateHz;  // best_frames.csv, for `evovox serve`
    result = locomotion::simulate_locomotion(best->phenotype, library, options, &rec);
    convergence = locomotion::converge_time_step(best->phenotype, library, options, search);
    step_check = locomotion::first_halving(*convergence);
    // VoxCad has one phase per material and no neural controllers: a robot with its own
    // controller (engine es) has no .vxa; best_robot.json carries it and `evovox simulate` replays it.
    if (!body.body.has_controller()) {
      save_vxa_file(dir / "best_robot.vxa", body.body, library,
                    softbody::vxa_from_physics(options.physics, options.settle_time_s + settings.actuation_cycles() / settings.frequency_hz,
                                               options.settle_time_s));
    }
    write_trajectory_csv(dir / "best_trajectory.csv", rec);
    write_frames_csv(dir / "best_frames.csv", rec);
  } else {
    softbody::FrameRecording frames;
    frames.frame_interval_s = 1.0 / kReplayFrameRateHz;  // best_frames.csv: the replay in `evovox serve`
    caged = cage::simulate_cage(best->phenotype, library, problem.cage->options(), &frames);
    write_frames_csv(dir / "best_frames.csv", frames);
    {
      // The robot standing in its cage (gold, as the seed's figures draw it).
      std::vector<Material> with_cage = library.materials();
      Material wall;
      wall.name = "cage";
      wall.youngs_modulus_pa = problem.cage->options().wall_youngs_modulus_pa;
      wall.poisson_ratio = 0.3;
      wall.density_kg_per_m3 = 1000.0;
      wall.color = Rgb{212, 160, 23};
      wall.source = "the cage of chapter 3 (rigid and immobile in the simulation)";
      with_cage.push_back(wall);
      const MaterialLibrary scene_library(library.name() + " and cage", "the robot's palette and the cage", with_cage);
      const VoxelLayout scene = cage::robot_in_cage(body.body, problem.cage->options().geometry,
                                                    static_cast<MaterialIndex>(with_cage.size()));
      geometry::write_layout_png(scene, scene_library, dir / "best_in_cage.png");
      // For VoxCad: the scene with the walls clamped by boundary conditions and surface voxels
      // colliding (the seed's VoxCad modification collided every voxel; VoxCad's own collides
      // surface voxels).
      const cage::CageOptions& caging = problem.cage->options();
      VxaEnvironment environment = softbody::vxa_from_physics(
          caging.physics, caging.settle_time_s + caging.actuation_cycles / caging.physics.actuation_frequency_hz,
          caging.settle_time_s);
      environment.self_collision = true;
      environment.fixed_boxes = cage::cage_fixed_boxes(caging.geometry, scene.size());
      save_vxa_file(dir / "best_in_cage.vxa", scene, scene_library, environment);
    }
    json positions = json::array();
    for (const auto& p : caged->final_positions_m) positions.push_back({p[0], p[1], p[2]});
    // The walls where the simulator has them, for replays with the cage (`evovox serve`).
    const double L = settings.voxel_size();
    const VoxelLayout walls = cage::cage_layout(problem.cage->options().geometry, L);
    const softbody::Vec3 origin = cage::cage_origin_m(problem.cage->options().geometry, best->phenotype.size(), L);
    json wall_centres = json::array();
    for (int z = 0; z < walls.size().nz; ++z)
      for (int y = 0; y < walls.size().ny; ++y)
        for (int x = 0; x < walls.size().nx; ++x)
          if (walls.at(x, y, z) != 0) {
            wall_centres.push_back({origin[0] + (x + 0.5) * L, origin[1] + (y + 0.5) * L, origin[2] + (z + 0.5) * L});
          }
    write_file_atomically(dir / "best_cage.json",
                          json{{"task", task.name()},
                               {"reach_voxels", caged->reach_voxels},
                               {"voxels_outside", caged->voxels_outside},
                               {"voxels", caged->voxels},
                               {"spans_full_face", caged->spans_full_face},
                               {"cage_layout", json::parse(cage::cage_layout(problem.cage->options().geometry,
                                                                              settings.voxel_size()).to_json_text())},
                               {"final_positions_m", positions},
                               {"voxel_size_m", L},
                               {"cage_voxel_centres_m", wall_centres}}
                                  .dump(1) +
                              "\n");
  }
  if (const std::string dot = evolution.best_genome_dot(); !dot.empty()) write_file_atomically(dir / "best_genome.dot", dot);
  json best_doc = core::best_record(task, *best);
  best_doc["layout"] = json::parse(body.body.to_json_text());
  write_file_atomically(dir / "best.json", best_doc.dump(2) + "\n");
  json summary = core::run_summary(task, evolution,
                                   {settings.seed, settings.generations, settings.population_size(),
                                    std::string(core::name_of(settings.selection)),
                                    std::string(core::name_of(settings.encoding)), pool.workers(), seconds});
  if (step_check) {
    summary["best_time_step_check"] = {{"time_step_s", step_check->time_step_s},
                                       {"displacement_voxels", step_check->displacement_voxels},
                                       {"half_step_displacement_voxels", step_check->half_step_displacement_voxels},
                                       {"relative_change", step_check->relative_change},
                                       {"completed", step_check->completed}};
  }
  if (convergence) summary["best_step_convergence"] = step_convergence_json(*convergence, search);
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
  if (!settings.quiet && electrical) {
    std::printf("run %s (seed %ld, electro): best robot of %zu voxels (%zu conductive) moved %.4f voxel lengths with "
                "%ld action potentials (fitness %.4f) at generation %d; %ld simulations, %.1f s\n",
                dir.c_str(), settings.seed, electrical->voxels, electrical->conductive_cells,
                electrical->displacement_voxels, electrical->firings, best->evaluation.fitness, best->generation,
                evolution.history().back().evaluations, seconds);
    std::printf("robot: %s, %s, %s, %s\n", (dir / "best_robot.json").c_str(), (dir / "best.png").c_str(),
                (dir / "best_membrane.png").c_str(), (dir / "best_frames.csv").c_str());
  } else if (!settings.quiet && caged) {
    std::printf("run %s (seed %ld, %s): best robot of %zu voxels reaches %.2f voxel lengths from the cage's centre, %ld "
                "voxels outside (fitness %.4f) at generation %d; spans a full face: %s; %ld simulations, %.1f s\n",
                dir.c_str(), settings.seed, task.name().c_str(), caged->voxels, caged->reach_voxels, caged->voxels_outside,
                best->evaluation.fitness, best->generation, caged->spans_full_face ? "yes" : "no",
                evolution.history().back().evaluations, seconds);
    std::printf("robot: %s, %s, %s, %s, %s, %s\n", (dir / "best_robot.json").c_str(), (dir / "best.png").c_str(),
                (dir / "best_in_cage.png").c_str(), (dir / "best_in_cage.vxa").c_str(), (dir / "best_cage.json").c_str(),
                (dir / "best_frames.csv").c_str());
  } else if (!settings.quiet) {
    std::printf("run %s (seed %ld): best robot moved %.4f voxel lengths (fitness %.4f) at generation %d; %ld simulations, "
                "%.1f s\n",
                dir.c_str(), settings.seed, result.displacement_voxels, best->evaluation.fitness, best->generation,
                evolution.history().back().evaluations, seconds);
    if (step_check && step_check->completed) {
      // Over the tolerance the distance owes something to the step (docs/soft-robots.md).
      const char* verdict = step_check->relative_change >= search.tolerance ? "over the tolerance" : "within it";
      std::printf("time step %.3g s; at half of it the best robot moves %.4f voxel lengths, a change of %.2f %% (%s)\n",
                  step_check->time_step_s, step_check->half_step_displacement_voxels,
                  100.0 * step_check->relative_change, verdict);
    }
    if (convergence && convergence->converged) {
      std::printf("at a converged step, %.3g s, the best robot moves %.4f voxel lengths (%s)\n",
                  convergence->chosen_time_step_s(), convergence->result.displacement_voxels,
                  convergence->message.c_str());
    } else if (convergence) {
      std::printf("time-step search: %s; quote this robot's distance as a distribution (simulate --ensemble at a "
                  "fine step)\n",
                  convergence->message.c_str());
    }
    std::printf("robot: %s, %s, %s, %s\n",
                (dir / (body.body.has_controller() ? "best_robot.json" : "best_robot.vxa")).c_str(), (dir / "best.png").c_str(),
                (dir / "best_trajectory.csv").c_str(), (dir / "best_frames.csv").c_str());
  }
  return kExitSuccess;
}

struct SimulateSettings {
  std::string robot;
  std::string materials;
  int cycles = 10;
  double settle_s = 0.5;
  double frequency_hz = 4.0;
  std::string trajectory;
  std::string frames;
  double frame_rate_hz = 30.0;
  bool self_collision = false;
  std::string physics = "voxelyze";
  double dt_fraction = 0.0;  // read only when --dt-fraction is given; otherwise the model's (or the .vxa's)
  bool json_output = false;
  // Ensemble of nudged runs (locomotion/ensemble.h); 0 = the single run only.
  int ensemble = 0;
  double jitter_m_per_s = locomotion::EnsembleOptions{}.velocity_jitter_m_per_s;
  int threads = 0;
  // Time-step search (locomotion/step_convergence.h); the tolerance is read only when --converge
  // is given.
  locomotion::StepConvergenceOptions converge;
  // Chapter 4's robots: simulated with their membrane model (settings as for `robot --task electro`).
  std::string task = "locomotion";
  std::string pacemaker = "centre";
  std::string drive = "pacemaker";
  double pacemaker_rate_hz = 40.0;
  double evaluation_s = 0.5;
  std::string first_stroke = "contraction";
  // Chapter 3's robots: simulated in their cage (settings as for `robot --task cage-reach|cage-move`).
  std::string cage = runs::RobotSettings{}.cage;
  int aperture = runs::RobotSettings{}.aperture;
  // The cycles and the settling time apply only when set (by the command line or the file's
  // recorded run), so that each task keeps its own defaults otherwise.
  bool cycles_set = false;
  bool settle_set = false;
  // Settings taken from the robot file's "simulation" record (a run's best_robot.json).
  std::vector<std::string> recorded;
};

// A run's best_robot.json records how the run simulated it (runs::simulation_record): each
// setting the command line leaves out is taken from there, so the replay measures what the run
// measured. Returns the settings with what was taken listed in `recorded`.
// `given(option)`: whether the command line gave that option (it then wins over the record).
SimulateSettings with_recorded_simulation(SimulateSettings s, const std::function<bool(const char*)>& given) {
  s.cycles_set = given("--cycles");
  s.settle_set = given("--settle");
  if (fs::path(s.robot).extension() != ".json") return s;
  const json doc = read_json_file(s.robot);
  if (!doc.is_object() || !doc.contains("simulation")) return s;
  const json& r = doc.at("simulation");
  const std::string origin = s.robot + ": field 'simulation";
  if (!r.is_object()) throw InputError(origin + "' must be an object of simulation settings");
  const auto take = [&](const char* key, const char* option, auto apply) {
    if (!r.contains(key) || given(option)) return;
    apply(r.at(key), origin + "/" + key + "'");
    s.recorded.push_back(option);
  };
  const auto text = [](const json& v, const std::string& where) {
    if (!v.is_string()) throw InputError(where + " must be a string");
    return v.get<std::string>();
  };
  take("task", "--task", [&](const json& v, const std::string& where) {
    s.task = text(v, where);
    if (!runs::is_robot_task(s.task)) throw InputError(where + " = '" + s.task + "' (allowed: " + runs::kRobotTasks + ")");
  });
  take("cycles", "--cycles", [&](const json& v, const std::string& where) {
    s.cycles = json_int(v, where, 1, 100000);
    s.cycles_set = true;
  });
  take("settle_s", "--settle", [&](const json& v, const std::string& where) {
    s.settle_s = json_number(v, where, 0.0, 1e4);
    s.settle_set = true;
  });
  take("frequency_hz", "--frequency",
       [&](const json& v, const std::string& where) { s.frequency_hz = json_number(v, where, 1e-6, 1e6); });
  if (r.contains("physics_revision") &&
      !(r.at("physics_revision").is_number_integer() && r.at("physics_revision").get<long long>() == softbody::kPhysicsRevision)) {
    throw InputError(origin + "/physics_revision' = " + r.at("physics_revision").dump() + ": this evovox reads revision " +
                     std::to_string(softbody::kPhysicsRevision) + " (a record without one is read as written before 2026-12-24)");
  }
  take("physics", "--physics", [&](const json& v, const std::string& where) {
    // A record from before kPhysicsRevision replays in the model it was made with.
    s.physics = softbody::recorded_physics_name(text(v, where), r.contains("physics_revision"));
    softbody::parse_physics_model(s.physics, where);  // names the allowed models
  });
  take("self_collision", "--self-collision", [&](const json& v, const std::string& where) {
    if (!v.is_boolean()) throw InputError(where + " must be true or false");
    s.self_collision = v.get<bool>();
  });
  take("pacemaker", "--pacemaker", [&](const json& v, const std::string& where) { s.pacemaker = text(v, where); });
  take("drive", "--drive", [&](const json& v, const std::string& where) { s.drive = text(v, where); });
  take("pacemaker_rate_hz", "--pacemaker-rate",
       [&](const json& v, const std::string& where) { s.pacemaker_rate_hz = json_number(v, where, 1e-6, 1e4); });
  take("evaluation_s", "--evaluation-time",
       [&](const json& v, const std::string& where) { s.evaluation_s = json_number(v, where, 1e-6, 60.0); });
  take("first_stroke", "--first-stroke",
       [&](const json& v, const std::string& where) { s.first_stroke = text(v, where); });
  take("cage", "--cage", [&](const json& v, const std::string& where) { s.cage = text(v, where); });
  take("aperture", "--aperture",
       [&](const json& v, const std::string& where) { s.aperture = json_int(v, where, 1, 1000000); });
  return s;
}

// What every `simulate --json` report holds, whichever task scored the robot (its result type
// has these fields).
template <typename Result>
json simulation_json(const Result& result, const SimulateSettings& settings) {
  return json{{"settings_from_file", settings.recorded},  // the options taken from the robot file's run
              {"status", std::string(softbody::to_string(result.status))},
              {"message", result.message},
              {"valid_robot", result.valid_robot},
              {"voxels", result.voxels},
              {"time_step_s", result.time_step_s},
              {"steps", result.steps},
              {"simulated_time_s", result.simulated_time_s}};
}

// A diverged simulation is a numerical failure: said on stderr and in the exit code.
int simulation_exit_code(const std::string& robot, softbody::SimulationStatus status, const std::string& message) {
  if (status == softbody::SimulationStatus::kDiverged) {
    std::fprintf(stderr, "evovox: %s: the simulation diverged (%s)\n", robot.c_str(), message.c_str());
    return kExitComputationFailed;
  }
  return kExitSuccess;
}

// The robot-run settings a simulation stands for: the task's as `evovox robot` would use them,
// with no muscle or fill rule (simulation takes any body; the rules belong to a fitness). The
// cycles and the settling time only when set (given, or recorded in the robot file), so that each
// task keeps its own defaults.
runs::RobotSettings robot_settings_of(const SimulateSettings& s) {
  runs::RobotSettings r;
  r.task = s.task;
  if (s.cycles_set) r.cycles = s.cycles;
  r.frequency_hz = s.frequency_hz;
  if (s.settle_set) r.settle_s = s.settle_s;
  r.self_collision = s.self_collision;
  r.physics = s.physics;
  r.min_fill = 0.0;
  r.min_muscle = 0.0;
  r.min_muscle_grid = 0.0;
  r.pacemaker = s.pacemaker;
  r.drive = s.drive;
  r.pacemaker_rate_hz = s.pacemaker_rate_hz;
  r.evaluation_s = s.evaluation_s;
  r.first_stroke = s.first_stroke;
  r.cage = s.cage;
  r.aperture = s.aperture;
  return r;
}

// `simulate --task electro`: the robot's waves and walk, as the electro task scores them.
int simulate_electro_robot(const SimulateSettings& s, const CLI::App& command, const VoxelLayout& layout,
                           const MaterialLibrary& library) {
  electro::ElectroOptions options = runs::electro_options(robot_settings_of(s), layout.size());
  if (command.count("--dt-fraction") > 0) options.physics.time_step_safety = s.dt_fraction;
  electro::ElectroRecording rec;
  rec.frame_interval_s = s.frames.empty() ? 0.0 : 1.0 / s.frame_rate_hz;
  const electro::ElectroResult result = electro::simulate_electro(layout, library, options, &rec);
  if (!s.frames.empty()) write_electro_frames_csv(s.frames, rec);
  if (s.json_output) {
    json out = simulation_json(result, s);
    out.update(json{{"displacement_voxels", result.displacement_voxels},
                    {"fitness", result.fitness},
                    {"conductive_cells", result.conductive_cells},
                    {"firings", result.firings},
                    {"pacemaker_beats", result.beats}});
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    print_status(result.status, result.message);
    std::printf("robot: %zu voxels, %zu conductive; time step %.3g s, %ld steps, %.3f s simulated\n", result.voxels,
                result.conductive_cells, result.time_step_s, result.steps, result.simulated_time_s);
    std::printf("waves: %ld action potentials, %ld pacemaker beats\n", result.firings, result.beats);
    std::printf("displacement: %.4f voxel lengths; fitness %.4f\n", result.displacement_voxels, result.fitness);
    if (!s.frames.empty()) std::printf("frames: %s (%zu frames)\n", s.frames.c_str(), rec.frames.size());
  }
  return simulation_exit_code(s.robot, result.status, result.message);
}

// `simulate --task cage-reach|cage-move`: the robot standing in its cage, scored as the cage task
// scores it (both behaviours are reported; the task names which one is the fitness).
int simulate_caged_robot(const SimulateSettings& s, const CLI::App& command, const VoxelLayout& layout,
                         const MaterialLibrary& library) {
  cage::CageOptions options = runs::cage_options(robot_settings_of(s));
  if (command.count("--dt-fraction") > 0) options.physics.time_step_safety = s.dt_fraction;
  std::string error;
  if (!options.geometry.fits(layout.size(), &error)) throw InputError(s.robot + ": --cage " + s.cage + ": " + error);
  softbody::FrameRecording rec;
  rec.frame_interval_s = s.frames.empty() ? 0.0 : 1.0 / s.frame_rate_hz;
  const cage::CageResult result = cage::simulate_cage(layout, library, options, s.frames.empty() ? nullptr : &rec);
  if (!s.frames.empty()) write_frames_csv(s.frames, rec);
  if (s.json_output) {
    json out = simulation_json(result, s);
    out.update(json{{"task", s.task},
                    {"reach_voxels", result.reach_voxels},
                    {"voxels_outside", result.voxels_outside},
                    {"spans_full_face", result.spans_full_face},
                    {"actuated_voxels", result.actuated_voxels},
                    {"cage", s.cage},
                    {"aperture", s.aperture},
                    {"physics", std::string(softbody::to_string(options.physics.model))}});
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    print_status(result.status, result.message);
    std::printf("robot: %zu voxels, %zu actuated, in a %s cage with apertures of %d; time step %.3g s, %ld steps, %.3f s "
                "simulated\n",
                result.voxels, result.actuated_voxels, s.cage.c_str(), s.aperture, result.time_step_s, result.steps,
                result.simulated_time_s);
    std::printf("reach: %.4f voxel lengths from the cage's centre axis; %ld voxels outside the cage (%s is the fitness); "
                "spans a full face: %s\n",
                result.reach_voxels, result.voxels_outside, s.task == "cage-reach" ? "reach" : "voxels outside",
                result.spans_full_face ? "yes" : "no");
    if (!s.frames.empty()) std::printf("frames: %s (%zu frames)\n", s.frames.c_str(), rec.frames.size());
  }
  return simulation_exit_code(s.robot, result.status, result.message);
}

int run_simulate(const SimulateSettings& asked, const CLI::App& command) {
  const SimulateSettings s =
      with_recorded_simulation(asked, [&command](const char* option) { return command.count(option) > 0; });
  if (!s.recorded.empty() && !s.json_output) {
    std::string taken;
    for (const std::string& option : s.recorded) taken += (taken.empty() ? "" : ", ") + option;
    std::printf("as its run simulated it (%s's simulation record): %s\n", s.robot.c_str(), taken.c_str());
  }
  LoadedLayout loaded = load_layout_or_vxa(s.robot, s.materials.empty() ? "soft-robot" : s.materials,
                                           command.count("--materials") > 0);
  const VoxelLayout& layout = loaded.layout;
  const MaterialLibrary& library = loaded.library;
  const std::optional<VxaEnvironment>& environment = loaded.environment;
  refuse_graded_layout(s.robot, layout, library.size(), "the soft-body model holds one material per voxel");
  if (s.task != "locomotion" && s.ensemble > 0) {
    throw InputError("--ensemble: simulates locomotion robots only (not --task " + s.task + ")");
  }
  const bool converge = command.count("--converge") > 0;
  if (s.task != "locomotion" && converge) {
    throw InputError("--converge: searches the step of locomotion robots only (not --task " + s.task + ")");
  }
  if (!converge && (command.count("--max-halvings") > 0 || command.count("--agreeing-halvings") > 0)) {
    throw InputError("--max-halvings and --agreeing-halvings: set the search of --converge, which is not given");
  }
  refuse_if_given(command, {"--jitter"}, s.ensemble == 0, "nudges the members of --ensemble, which is not given");
  refuse_if_given(command, {"--frame-rate"}, s.frames.empty(), "sets the rate of --frames, which is not given");
  refuse_options_of_other_tasks(s.task, command);
  if (s.task == "electro") return simulate_electro_robot(s, command, layout, library);
  if (s.task == "cage-reach" || s.task == "cage-move") return simulate_caged_robot(s, command, layout, library);
  // Chapter 4's cells actuate only by their membrane model: heating their muscles would be
  // another robot.
  const bool task_given = command.count("--task") > 0 ||
                          std::find(s.recorded.begin(), s.recorded.end(), "--task") != s.recorded.end();
  if (electro::find_cell_palette(library) && !task_given) {
    throw InputError(s.robot + ": its palette '" + library.name() +
                     "' has chapter 4's cells; simulate it with --task electro (and the run's --pacemaker, --drive, "
                     "--pacemaker-rate, --evaluation-time, --first-stroke), or --task locomotion to heat its muscles");
  }
  runs::RobotSettings r = robot_settings_of(s);
  r.settle_s = s.settle_s;  // the default settling of walking robots, unless a .vxa says otherwise
  // A .vxa file carries its environment: it applies unless the command line says otherwise. One
  // written by evovox settles for its Evovox/SettleTime; another tool's runs its clock from t = 0
  // and is measured from there (VoxCad has no settling phase).
  if (environment && command.count("--frequency") == 0) r.frequency_hz = environment->actuation_frequency_hz;
  if (environment && command.count("--settle") == 0) r.settle_s = environment->evovox_settle_time_s.value_or(0.0);
  // Its stop condition (a simulated time) sets the cycles measured, unless --cycles does: a file
  // of an evovox run stops after the run's cycles, another tool's at its own time.
  if (environment && command.count("--cycles") == 0 && environment->stop_time_s > 0.0) {
    const double settle = r.settle_s.value_or(0.0);
    const double exact = (environment->stop_time_s - settle) * r.frequency_hz;
    char text[320];
    // Checked before rounding: a count beyond long's range has no defined rounding.
    if (!(exact >= 0.5 && exact < 100000.5)) {
      std::snprintf(text, sizeof text,
                    "%s: its StopConditionValue %.6g s holds %.3g actuation cycles of %.6g Hz after %.6g s of settling "
                    "(allowed 1..100000); give --cycles",
                    s.robot.c_str(), environment->stop_time_s, exact, r.frequency_hz, settle);
      throw InputError(text);
    }
    const long cycles = std::lround(exact);
    r.cycles = static_cast<int>(cycles);
    if (std::abs(exact - static_cast<double>(cycles)) > 1e-6 * exact && !s.json_output) {
      std::printf("the .vxa stops at %.6g s, %.4g cycles of %.6g Hz after %.6g s of settling: simulated for %ld whole "
                  "cycles (to %.6g s)\n",
                  environment->stop_time_s, exact, r.frequency_hz, settle, cycles, settle + cycles / r.frequency_hz);
    }
  }
  locomotion::LocomotionOptions options = runs::locomotion_options(r);
  if (environment) {
    options.physics = softbody::physics_from_vxa(*environment, options.physics);
    // The command line's frequency and model win over the file's.
    options.physics.actuation_frequency_hz = r.frequency_hz;
    if (command.count("--physics") > 0) options.physics.model = softbody::parse_physics_model(s.physics, "--physics");
    std::string error;
    if (!options.IsValid(&error)) throw InputError(s.robot + ": environment: " + error);
  }
  if (command.count("--dt-fraction") > 0) options.physics.time_step_safety = s.dt_fraction;
  locomotion::Recording rec;
  rec.frame_interval_s = s.frames.empty() ? 0.0 : 1.0 / s.frame_rate_hz;
  std::optional<locomotion::EnsembleOptions> ensemble_options;
  if (s.ensemble > 0) {
    ensemble_options.emplace();
    ensemble_options->members = s.ensemble;
    ensemble_options->velocity_jitter_m_per_s = s.jitter_m_per_s;
    ensemble_options->threads = s.threads;
  }
  // With --ensemble the search compares the ensembles' means: asking for one says the robot's
  // displacement is a distribution, and the step is chosen for it.
  locomotion::StepConvergenceOptions search = s.converge;
  search.ensemble = ensemble_options;
  std::optional<locomotion::StepConvergence> convergence;
  std::optional<locomotion::EnsembleSummary> ensemble;
  locomotion::LocomotionResult result;
  if (converge) {
    std::string error;
    if (!search.IsValid(&error)) throw InputError("--converge, --max-halvings, --agreeing-halvings, --ensemble: " + error);
    // The search's own run and ensemble at the step it found (the starting step's if none) are
    // the result, with the run's trajectory and frames: nothing is simulated again.
    convergence = locomotion::converge_time_step(layout, library, options, search, &rec);
    result = convergence->result;
    ensemble = convergence->ensemble;
  } else {
    result = locomotion::simulate_locomotion(layout, library, options, &rec);
    if (ensemble_options) ensemble = locomotion::simulate_ensemble(layout, library, options, *ensemble_options);
  }
  if (!s.trajectory.empty()) write_trajectory_csv(s.trajectory, rec);
  if (!s.frames.empty()) write_frames_csv(s.frames, rec);
  if (s.json_output) {
    json out = simulation_json(result, s);
    out.update(json{{"displacement_voxels", result.displacement_voxels},
                    {"fitness", result.fitness},
                    {"start_m", result.start_m},
                    {"settled_centre_of_mass_m", result.start_m},
                    {"physics", std::string(softbody::to_string(options.physics.model))},
                    {"end_m", result.end_m},
                    {"actuated_voxels", result.actuated_voxels},
                    {"links", result.links}});
    if (ensemble) out["ensemble"] = ensemble_json(*ensemble, s.jitter_m_per_s);
    if (convergence) out["time_step_convergence"] = step_convergence_json(*convergence, search);
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    if (convergence) print_step_convergence(*convergence, ensemble_options.has_value());
    print_result(result);
    // Which model ran: a file may have chosen it, from before physics revision 2 as well.
    std::printf("physics: %s\n", std::string(softbody::to_string(options.physics.model)).c_str());
    if (!s.trajectory.empty()) std::printf("trajectory: %s\n", s.trajectory.c_str());
    if (!s.frames.empty()) std::printf("frames: %s (%zu frames)\n", s.frames.c_str(), rec.frames.size());
    if (ensemble) print_ensemble(*ensemble, s.jitter_m_per_s);
  }
  if (const int code = simulation_exit_code(s.robot, result.status, result.message); code != kExitSuccess) return code;
  // Asked for a converged step and none was found: a numerical outcome, said and in the exit code.
  if (convergence && !convergence->converged) {
    std::fflush(stdout);  // the report first, then why the exit code
    std::fprintf(stderr, "evovox: %s: --converge: %s\n", s.robot.c_str(), convergence->message.c_str());
    return kExitComputationFailed;
  }
  return kExitSuccess;
}

}  // namespace

std::optional<VxaEnvironment> recorded_vxa_environment(const std::string& robot_file) {
  SimulateSettings s;
  s.robot = robot_file;
  s = with_recorded_simulation(s, [](const char*) { return false; });
  if (s.recorded.empty()) return std::nullopt;
  if (s.task == "electro") {
    throw InputError(robot_file + ": its run's task is electro: its cells act through chapter 4's membrane model, which "
                     "VoxCad does not have (a .vxa would heat them, another robot); `evovox simulate " + robot_file +
                     "` replays it, --format json keeps it");
  }
  // As `evovox robot` writes best_robot.vxa: settling, then the run's cycles at its frequency.
  const runs::RobotSettings r = robot_settings_of(s);
  const locomotion::LocomotionOptions options = runs::locomotion_options(r);
  return softbody::vxa_from_physics(options.physics, options.settle_time_s + r.actuation_cycles() / r.frequency_hz,
                                    options.settle_time_s);
}

Action register_robot_command(CLI::App& app) {
  auto s = std::make_shared<runs::RobotSettings>();
  auto distribution = std::make_shared<Distribution>(Distribution::kAuto);
  CLI::App* cmd = app.add_subcommand(
      "robot", "Evolve soft robots that walk (chapter 2), squeeze out of a cage (3) or walk by action potentials (4), "
               "and their controllers with them (5-6, --engine es)");
  cmd->add_option("--shape", s->shape, "Design grid NXxNYxNZ")->capture_default_str();
  cmd->add_option("--voxel-size", s->voxel_size_m, "Voxel edge in metres (default 0.01; electro 0.001)")
      ->check(kPositive);
  cmd->add_option("--materials", s->materials,
                  "Material palette: built-in name or JSON file (default soft-robot; electro: electro)");
  add_enum_option(*cmd, "--decoder", s->decoder,
                  "presence: chapter 2, presence + largest material output; hierarchical: chapter 3; two-traits: "
                  "chapter 4, present / conductive / muscle (the electro task's)",
                  "presence; electro: two-traits");
  add_enum_option(*cmd, "--encoding", s->encoding, "cppn: CPPN-NEAT; direct: one gene per voxel and output");
  cmd->add_option("--engine", s->engine,
                  "neat: CPPN-NEAT; es: chapters 5-6, a (mu + lambda) strategy over a body and a control network "
                  "(mu = lambda = population / 2; each robot carries its own phases and frequency)")
      ->check(CLI::IsMember({"neat", "es"}))
      ->capture_default_str();
  add_enum_option(*cmd, "--controller", s->controller,
                  "es: open-loop (a phase per voxel, 5-10 Hz) or closed-loop (6.2.5: a recurrent network per muscle with "
                  "touch and proprioception, 10 Hz clock, +-14 % strain)");
  add_enum_option(*cmd, "--protect", s->protect,
                  "es: innovation protection, Pareto selection on fitness and the body's (morphology) or controller's "
                  "(control) age (6.2.2, 6.2.9)");
  cmd->add_option("--change-threshold", s->change_threshold,
                  "es: fraction of the grid a body mutation must change to reset the age (6.2.10: 0.2, 0.4)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  add_enum_option(*cmd, "--freeze", s->freeze, "es: keep one network as it started (chapter 5)");
  cmd->add_flag("--comma", s->comma, "es: (mu, lambda) selection, parents die each generation");
  cmd->add_option("--generations", s->generations, "Generations")->check(CLI::Range(1, 10000000))->capture_default_str();
  cmd->add_option("--population", s->population,
                  "Population size (default 30; engine es 50: 25 parents and 25 mutants, chapter 6)")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--seed", s->seed, "Random seed")->capture_default_str();
  cmd->add_option("--threads", s->threads, "Simulation threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
  cmd->add_option("--cycles", s->cycles, "Actuation cycles measured (default 10; cage tasks and engine es 20)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--settle", s->settle_s, "Settling time before actuation, s (default 0.5; electro 0.05)")
      ->check(kNonNegative);
  cmd->add_option("--frequency", s->frequency_hz, "Actuation frequency, Hz")->check(kPositive)->capture_default_str();
  add_enum_option(*cmd, "--penalty", s->penalty, "Fitness penalty (section 2.4.2)");
  cmd->add_option("--step-tolerance", s->step_tolerance,
                  "Locomotion: also simulate every robot at half its time step and divide the fitness of one whose "
                  "displacement changes by more than this fraction (e.g. 0.02) by change / tolerance, so that evolution "
                  "does not select what one step rewards (triples the cost; default off)")
      ->check(kPositive)
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--min-fill", s->min_fill, "Smallest fraction of the grid a valid robot fills (default 0; engine es 0.1)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--min-muscle", s->min_muscle,
                  "Smallest fraction of a valid robot's voxels that are actuated (default: one voxel)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--min-muscle-grid", s->min_muscle_grid,
                  "Smallest fraction of the grid a valid robot has actuated (default 0; engine es 0.05, 5.3.3)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--self-collision", s->self_collision, "Surface voxels collide with each other (off, as in Voxelyze)");
  cmd->add_option("--physics", s->physics,
                  "Soft-body model: voxelyze (Voxelyze's, term by term), voxelyze-mid-frame (the same in a symmetric "
                  "link frame: evovox's voxelyze until 2026-12-24), voxelyze-corrected (mid frame, its floor, damping "
                  "and friction made physical) or classic (evovox's first model)")
      ->capture_default_str();
  cmd->add_option("--checkpoint-every", s->checkpoint_every, "Write checkpoint.json every K generations")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--runs", s->runs, "Independent runs with consecutive seeds (out/seed-N each; across ranks under mpirun)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  add_distribute_option(*cmd, *distribution);
  add_enum_option(*cmd, "--selection", s->selection,
                  "fitness: NEAT; pareto: multi-objective NEAT on the task's objectives (chapter 3: behaviour and size, "
                  "ties on a front to the behaviour); random: parents drawn at random");
  cmd->add_option("--survival-fraction", s->survival_fraction,
                  "Engine neat: the best share of each species that may be parents (NEAT's survival threshold; "
                  "neat-python's is 0.2); 1: every member")
      ->capture_default_str();
  cmd->add_option("--task", s->task,
                  "locomotion (chapter 2: walk); cage-reach or cage-move (chapter 3: reach out of, or get out of, a cage "
                  "through its apertures); electro (chapter 4: walk by action potentials through conductive cells)")
      ->check(CLI::IsMember({"locomotion", "cage-reach", "cage-move", "electro"}))
      ->capture_default_str();
  cmd->add_option("--pacemaker", s->pacemaker,
                  "Electro: the pacemaker's cell, centre, top-centre, top-corner (section 4.3.1) or X,Y,Z")
      ->capture_default_str();
  cmd->add_option("--drive", s->drive, "Electro: what starts the waves, pacemaker or touch (touch sensors, 4.3.3)")
      ->check(CLI::IsMember({"pacemaker", "touch"}))
      ->capture_default_str();
  cmd->add_option("--pacemaker-rate", s->pacemaker_rate_hz,
                  "Electro: pacemaker beats per second (4.3.2: 40, or 80, one per refractory period)")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--evaluation-time", s->evaluation_s, "Electro: simulated time after settling, s (0.5: 20 beats at 40)")
      ->check(CLI::Range(1e-6, 60.0))
      ->capture_default_str();
  cmd->add_option("--first-stroke", s->first_stroke,
                  "Electro: a firing muscle's first half-cycle, contraction or expansion (4.3.4)")
      ->check(CLI::IsMember({"contraction", "expansion"}))
      ->capture_default_str();
  cmd->add_option("--cage", s->cage, "Cage tasks: footprint x footprint x height, voxels")->capture_default_str();
  cmd->add_option("--aperture", s->aperture, "Cage tasks: diameter of the hole in each wall, voxels")
      ->check(CLI::Range(1, 200))
      ->capture_default_str();
  cmd->add_option("--out", s->out, "Run directory")->capture_default_str();
  cmd->add_option("--resume", s->resume_dir, "Continue the run in this directory")->check(CLI::ExistingDirectory);
  cmd->add_option("--config", s->config_file,
                  "JSON or TOML (*.toml) file with any of these settings (the command line wins)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--quiet", s->quiet, "No progress output");
  return [s, distribution, cmd]() {
    // Settings checked only once a robot exists (its time step) name the settings file too.
    runs::RobotSettings settings = *s;
    return with_settings_origin(settings_origin(*s),
                                [&]() { return run_robot(settings, *distribution, *cmd); });
  };
}

Action register_simulate_command(CLI::App& app) {
  auto s = std::make_shared<SimulateSettings>();
  CLI::App* cmd = app.add_subcommand("simulate", "Simulate one soft body or robot: settled pose, displacement, status, trajectory");
  cmd->add_option("robot", s->robot,
                  "Robot: a layout JSON (e.g. a run's best_robot.json, whose recorded run settings apply where the "
                  "command line is silent) or a VoxCad .vxa (whose palette and environment apply)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--materials", s->materials, "Material palette (default: soft-robot, or the .vxa's own)");
  cmd->add_option("--cycles", s->cycles,
                  "Actuation cycles (default: the robot file's recorded run, else 10; cage tasks 20, as `robot` "
                  "measures them)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--settle", s->settle_s, "Settling time before actuation, s")->check(kNonNegative)->capture_default_str();
  cmd->add_option("--frequency", s->frequency_hz, "Actuation frequency, Hz")->check(kPositive)->capture_default_str();
  cmd->add_option("--trajectory", s->trajectory, "Write time, centre of mass and energy as CSV (100 rows per second)");
  cmd->add_option("--frames", s->frames, "Write every voxel's position as CSV at --frame-rate");
  cmd->add_option("--frame-rate", s->frame_rate_hz, "Frames per second for --frames")->check(kPositive)->capture_default_str();
  cmd->add_flag("--self-collision", s->self_collision, "Surface voxels collide with each other");
  cmd->add_option("--physics", s->physics,
                  "Soft-body model: voxelyze (Voxelyze's, term by term), voxelyze-mid-frame (the same in a symmetric "
                  "link frame: evovox's voxelyze until 2026-12-24), voxelyze-corrected (mid frame, its floor, damping "
                  "and friction made physical) or classic (evovox's first); a .vxa from evovox names its own")
      ->capture_default_str();
  cmd->add_option("--dt-fraction", s->dt_fraction,
                  "Time step as a fraction of the stable step (default: the model's, 0.45 voxelyze, 0.225 "
                  "voxelyze-corrected, 0.9 classic, or the .vxa's DtFrac); halve it to check that a result has converged")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_flag("--json", s->json_output, "Machine-readable output");
  cmd->add_option("--ensemble", s->ensemble,
                  "Also simulate N runs nudged by --jitter and report the displacement's distribution (an unstable "
                  "gait's single run is one sample of it); with --converge, at every step tried, and the search "
                  "compares their means")
      ->check(CLI::Range(2, 100000));
  cmd->add_option("--jitter", s->jitter_m_per_s, "Ensemble: largest nudge to each velocity component of every voxel when actuation starts, m/s")
      ->check(CLI::Range(1e-12, 1.0))
      ->capture_default_str();
  cmd->add_option("--threads", s->threads, "Ensemble: simulation threads (0 = all cores; the result does not depend on it)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--converge", s->converge.tolerance,
                  "Choose the step for this robot: halve it from --dt-fraction's (or the model's) until each of "
                  "--agreeing-halvings halvings changes the displacement (with --ensemble, the ensemble's mean, "
                  "within its 95 % interval) by less than this fraction (e.g. 0.02); report every step tried and simulate at the one found (at the "
                  "starting step, with exit 1, if none is)")
      ->check(CLI::Range(1e-6, 1.0));
  cmd->add_option("--max-halvings", s->converge.max_halvings,
                  "--converge: halvings tried at most (each doubles a run's cost)")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  cmd->add_option("--agreeing-halvings", s->converge.agreeing_halvings,
                  "--converge: consecutive halvings that must each stay within the tolerance")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  cmd->add_option("--task", s->task,
                  "locomotion: actuate by the temperature (chapter 2); cage-reach or cage-move: the same in its cage, "
                  "scored as chapter 3's tasks; electro: by chapter 4's membrane model")
      ->check(CLI::IsMember({"locomotion", "cage-reach", "cage-move", "electro"}))
      ->capture_default_str();
  cmd->add_option("--cage", s->cage, "Cage tasks: footprint x footprint x height, voxels")->capture_default_str();
  cmd->add_option("--aperture", s->aperture, "Cage tasks: diameter of the hole in each wall, voxels")
      ->check(CLI::Range(1, 200))
      ->capture_default_str();
  cmd->add_option("--pacemaker", s->pacemaker, "Electro: the pacemaker's cell (centre, top-centre, top-corner, X,Y,Z)")
      ->capture_default_str();
  cmd->add_option("--drive", s->drive, "Electro: pacemaker or touch")
      ->check(CLI::IsMember({"pacemaker", "touch"}))
      ->capture_default_str();
  cmd->add_option("--pacemaker-rate", s->pacemaker_rate_hz, "Electro: beats per second")
      ->check(kPositive)
      ->capture_default_str();
  cmd->add_option("--evaluation-time", s->evaluation_s, "Electro: simulated time after settling, s")
      ->check(CLI::Range(1e-6, 60.0))
      ->capture_default_str();
  cmd->add_option("--first-stroke", s->first_stroke, "Electro: contraction or expansion")
      ->check(CLI::IsMember({"contraction", "expansion"}))
      ->capture_default_str();
  return [s, cmd]() {
    // Outputs first: an ensemble or a step search can take hours.
    if (!s->trajectory.empty()) prepare_output_file(s->trajectory, "--trajectory");
    if (!s->frames.empty()) prepare_output_file(s->frames, "--frames");
    // A .vxa file brings its environment (frequency, time step, materials): name it in errors.
    return with_settings_origin(s->robot, [&]() { return run_simulate(*s, *cmd); });
  };
}

}  // namespace evovox::cli
