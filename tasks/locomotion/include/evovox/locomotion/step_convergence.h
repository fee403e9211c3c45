#pragma once
// A time step chosen for one robot: halve the step until the robot's displacement stops changing.
// No single step fraction makes every evolved gait converge (docs/soft-robots.md, "Time-step
// convergence": at each of 19 fractions one of five robots changes by over 2 % on halving), but
// most robots have a step from which halving changes them by less than a tolerance; this search
// finds it, or says that the robot has none in the range searched (a gait that tips or sticks and
// slips, whose displacement is not a continuous function of the step).

#include <string>
#include <vector>

#include "evovox/locomotion/locomotion_task.h"

namespace evovox::locomotion {

struct StepConvergenceOptions {
  // A step has converged when halving it changes the displacement by less than this, relative to
  // the finer step's displacement.
  double tolerance = 0.02;
  // Consecutive halvings that must each stay within the tolerance. Two, because one halving can
  // agree by chance on a gait that tips: the robot of seed 2 changes by 0.8 % from 0.225 to
  // 0.1125 of the stable step and by 8.1 % at the next halving.
  int agreeing_halvings = 2;
  // Halvings tried at most; the finest step is the starting one / 2^max_halvings. Each halving
  // doubles a simulation's cost, so the search costs up to 2^(max_halvings + 1) - 1 runs at the
  // starting step.
  int max_halvings = 5;

  bool IsValid(std::string* error) const;
};

// |fine - coarse| / |fine|: 0 when both are 0, 1 when only the fine one is.
double relative_change_on_halving(double coarse_voxels, double fine_voxels);

struct StepTrial {
  double time_step_s = 0.0;
  double displacement_voxels = 0.0;
  softbody::SimulationStatus status = softbody::SimulationStatus::kRunning;
  bool valid_robot = false;
  // Against the next (half) step's trial; 0 on the last trial.
  double change_on_halving = 0.0;
};

struct StepConvergence {
  // The starting step (the options' rule or fixed step), then each halving, in order.
  std::vector<StepTrial> trials;
  bool converged = false;
  // Index into trials of the converged step: the coarsest from which agreeing_halvings halvings
  // each changed the displacement by less than the tolerance. 0 when not converged.
  std::size_t chosen = 0;
  // How the search ended, in words (the step found, or why none was).
  std::string message;
  // The simulation at the chosen step, or at the starting step when none converged: the result to
  // report, kept so that a caller need not simulate the robot once more.
  LocomotionResult result;
  double chosen_time_step_s() const { return trials.empty() ? 0.0 : trials[chosen].time_step_s; }
};

// Simulates the robot under `options`, then at half, a quarter, ... of the step that used, until
// `search` is satisfied or its halvings run out. Stops early if a simulation diverges or the
// robot is invalid (no step converges then). With `recording`, every trial is recorded at its
// intervals and `recording` ends as the trial of `result` (the search keeps the last
// agreeing_halvings + 1 trials' recordings and the first's). Throws InputError for invalid options
// (either kind).
StepConvergence converge_time_step(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                   const LocomotionOptions& options, const StepConvergenceOptions& search,
                                   Recording* recording = nullptr);

}  // namespace evovox::locomotion
