// Example 5: a walking soft robot through the library (Cheney 2017, chapter 2).
//
// Shows the pieces `evovox robot` wires together: the soft-robot palette (tissue, bone, two
// muscles in antiphase), the locomotion task (settle, actuate, measure the centre of mass), the
// chapter-2 CPPN decoder (presence, then one output per material) and CPPN-NEAT driving it;
// then the best robot simulated again with its trajectory recorded, the energy bookkeeping that
// lets a user trust the run, and a search for the time step at which its distance is a
// measurement (halving the step no longer changes it; docs/soft-robots.md).
//
// Sample runs:
//   build/examples/ex5_walking_robot            # 3x3x3 robots, population 8, 4 generations
//   build/examples/ex5_walking_robot 12         # 12 generations
// Exit code 0 when the best robot moved, its re-simulation (and the step search's first run, at
// the same step) reproduces the recorded displacement exactly, and the best-ever displacement
// never decreased.

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "evovox/core/evaluation_pool.h"
#include "evovox/engines/cppn_evolution.h"
#include "evovox/locomotion/locomotion_task.h"
#include "evovox/locomotion/step_convergence.h"
#include "evovox/softbody/robot.h"

int main(int argc, char** argv) {
  using namespace evovox;
  const int generations = argc > 1 ? std::atoi(argv[1]) : 4;

  // 1. The palette: which materials are muscle (they have a thermal expansion) and which not.
  const MaterialLibrary palette = MaterialLibrary::builtin("soft-robot");
  const softbody::MaterialRoles roles = softbody::material_roles(palette);
  std::printf("palette '%s': %zu passive, %zu actuated materials\n", palette.name().c_str(), roles.passive.size(),
              roles.actuated.size());

  // 2. The task: settle 0.2 s under gravity, then 3 actuation cycles at 4 Hz; fitness is the
  //    horizontal distance of the centre of mass in voxel lengths.
  locomotion::LocomotionOptions options;
  options.settle_time_s = 0.2;
  options.actuation_cycles = 3;
  const locomotion::LocomotionTask task(palette, options);

  // 3. The chapter-2 decoder over a 3x3x3 grid of 1 cm voxels.
  cppn::DecoderSpec decoder{cppn::DecoderKind::kPresenceArgmax, {}, std::nullopt};
  for (std::size_t m = 1; m <= palette.size(); ++m) decoder.materials.push_back(static_cast<MaterialIndex>(m));
  const GridSize grid{3, 3, 3};
  const double voxel_m = 0.01;

  // 4. CPPN-NEAT over the threaded pool.
  engines::NeatOptions neat;
  neat.population_size = 8;
  core::EvaluationPool pool(task, 2);
  engines::CppnEvolution evolution(neat, cppn::chapter2_inputs(), decoder, grid, voxel_m, pool, 1);
  for (int g = 0; g < generations; ++g) {
    const core::GenerationStats& s = evolution.step();
    std::printf("generation %d: best %.4f, best ever %.4f voxel lengths\n", s.generation, s.best_fitness,
                s.best_ever_fitness);
  }
  if (!evolution.best()) {
    std::printf("no valid robot\n");
    return 1;
  }

  // 5. The best robot again, recorded: where it went and how its energy moved.
  const core::BestIndividual& best = *evolution.best();
  locomotion::Recording recording;
  const locomotion::LocomotionResult again = locomotion::simulate_locomotion(best.phenotype, palette, options, &recording);
  const locomotion::TrajectorySample& first = recording.trajectory.front();
  const locomotion::TrajectorySample& last = recording.trajectory.back();
  std::printf("best robot: %zu voxels (%zu actuated), %.4f voxel lengths in %.2f s, %ld steps of %.3g s\n", again.voxels,
              again.actuated_voxels, again.displacement_voxels, again.simulated_time_s, again.steps, again.time_step_s);
  std::printf("energy: kinetic %.3g J -> %.3g J, potential %.3g J -> %.3g J\n", first.kinetic_energy_j,
              last.kinetic_energy_j, first.potential_energy_j, last.potential_energy_j);

  // 6. The step: halve it until two halvings in a row each change the distance by under 2 %.
  //    Evolution selects among other things what one step rewards; a champion's distance is
  //    quoted at a step where it has converged, or as a distribution when there is none.
  const locomotion::StepConvergence search =
      locomotion::converge_time_step(best.phenotype, palette, options, locomotion::StepConvergenceOptions{});
  for (const locomotion::StepTrial& t : search.trials) {
    std::printf("  step %.3g s: %.4f voxel lengths\n", t.time_step_s, t.displacement_voxels);
  }
  std::printf("%s\n", search.message.c_str());

  // 7. Checks: it moved, the simulation is deterministic, the best ever never got worse.
  bool monotone = true;
  const auto& history = evolution.history();
  for (std::size_t g = 1; g < history.size(); ++g) {
    monotone = monotone && history[g].best_ever_fitness >= history[g - 1].best_ever_fitness;
  }
  const bool reproduced = again.displacement_voxels == best.evaluation.objectives.at(0) &&
                          search.trials.front().displacement_voxels == again.displacement_voxels;
  return again.displacement_voxels > 0.0 && reproduced && monotone ? 0 : 1;
}
