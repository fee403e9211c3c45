#pragma once
// A robot's distance at its time step and at half of it. Evolution selects, among other things,
// what one integration step rewards: the fittest robot of a run is the one most likely to owe
// part of its distance to the step (docs/soft-robots.md, "Time-step convergence"). Every robot
// run reports this check for its best robot.

#include "evovox/locomotion/locomotion_task.h"
#include "evovox/locomotion/step_convergence.h"

namespace evovox::locomotion {

struct StepCheck {
  double time_step_s = 0.0;             // the step the robot was scored with
  double displacement_voxels = 0.0;     // at that step
  double half_step_displacement_voxels = 0.0;
  // |half - full| / |half| (0 when both are 0, 1 when only the half-step distance is).
  double relative_change = 0.0;
  bool completed = false;  // both simulations completed (neither diverged, the robot valid)
};

// Simulates the robot again with a fixed step of half the one `scored` (its simulation under
// `options`) used. Throws InputError for invalid options.
StepCheck check_time_step(const VoxelLayout& phenotype, const MaterialLibrary& library,
                          const LocomotionOptions& options, const LocomotionResult& scored);

// The same check read off a step search (converge_time_step): its first two trials are the
// robot at its step and at exactly half of it, so a caller that runs the search need not
// simulate the robot again for the check.
StepCheck first_halving(const StepConvergence& search);

}  // namespace evovox::locomotion
