#include "evovox/locomotion/step_check.h"

#include "evovox/locomotion/step_convergence.h"

namespace evovox::locomotion {

StepCheck check_time_step(const VoxelLayout& phenotype, const MaterialLibrary& library,
                          const LocomotionOptions& options, const LocomotionResult& full) {
  StepCheck check;
  check.time_step_s = full.time_step_s;
  check.displacement_voxels = full.displacement_voxels;
  if (!full.valid_robot || full.status != softbody::SimulationStatus::kCompleted) return check;
  // A fixed step of exactly half: the rule's cap (1/50 of an actuation period) could otherwise
  // keep a halved fraction from halving the step.
  LocomotionOptions half = options;
  half.physics.fixed_time_step_s = 0.5 * full.time_step_s;
  const LocomotionResult fine = simulate_locomotion(phenotype, library, half);
  check.half_step_displacement_voxels = fine.displacement_voxels;
  if (fine.status != softbody::SimulationStatus::kCompleted) return check;
  check.completed = true;
  check.relative_change = relative_change_on_halving(full.displacement_voxels, fine.displacement_voxels);
  return check;
}

StepCheck first_halving(const StepConvergence& search) {
  StepCheck check;
  if (search.trials.empty()) return check;
  const StepTrial& full = search.trials[0];
  check.time_step_s = full.time_step_s;
  check.displacement_voxels = full.displacement_voxels;
  // The search stops after a trial that diverged or whose robot the rules refuse.
  if (!full.valid_robot || full.status != softbody::SimulationStatus::kCompleted || search.trials.size() < 2) return check;
  const StepTrial& fine = search.trials[1];
  check.half_step_displacement_voxels = fine.displacement_voxels;
  if (fine.status != softbody::SimulationStatus::kCompleted) return check;
  check.completed = true;
  check.relative_change = relative_change_on_halving(full.displacement_voxels, fine.displacement_voxels);
  return check;
}

}  // namespace evovox::locomotion
