#pragma once
// A time step chosen for one robot: halve the step until the robot's displacement stops changing.
// No single step fraction makes every evolved gait converge (docs/soft-robots.md, "Time-step
// convergence": at each of 19 fractions one of five robots changes by over 2 % on halving), but
// most robots have a step from which halving changes them by less than a tolerance; this search
// finds it, or says that the robot has none in the range searched (a gait that tips or sticks and
// slips, whose displacement is not a continuous function of the step). For such a gait the search
// can compare ensembles' means instead (StepConvergenceOptions::ensemble): the distribution of
// its displacement may converge where no single run does.

#include <optional>
#include <string>
#include <vector>

#include "evovox/locomotion/ensemble.h"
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
  // Unset: each step's single run is compared (a stable gait, whose run is a measurement). Set:
  // each step also simulates this ensemble of nudged runs, and the search compares the ensembles'
  // means (a gait whose run is one sample of a distribution, as a robot that tips). A halving then
  // agrees only when the change's 95 % interval (change + 1.96 standard errors, from the two
  // means' standard errors) is within the tolerance, so that a noisy mean cannot agree by chance;
  // a wide distribution needs many members for that (about 2 (1.96 spread / tolerance)^2), and a
  // trial costs members + 1 runs.
  std::optional<EnsembleOptions> ensemble;

  bool IsValid(std::string* error) const;
};

// |fine - coarse| / |fine|: 0 when both are 0, 1 when only the fine one is.
double relative_change_on_halving(double coarse_voxels, double fine_voxels);

struct StepTrial {
  double time_step_s = 0.0;
  double displacement_voxels = 0.0;
  softbody::SimulationStatus status = softbody::SimulationStatus::kRunning;
  bool valid_robot = false;
  // With StepConvergenceOptions::ensemble: the ensemble's mean displacement, the mean's standard
  // error (sd / sqrt(n)) and the relative spread (sd / |mean|) at this step; zero without one.
  double ensemble_mean_voxels = 0.0;
  double ensemble_standard_error_voxels = 0.0;
  double ensemble_relative_spread = 0.0;
  // What the search compares: the single run's displacement, or the ensemble's mean.
  double compared_voxels = 0.0;
  // Of compared_voxels, against the next (half) step's trial, and that change's standard error
  // (both relative to the finer trial's value; the error is 0 for single runs); 0 on the last trial.
  double change_on_halving = 0.0;
  double change_standard_error = 0.0;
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
  // With StepConvergenceOptions::ensemble: the ensemble at the same step as `result`.
  std::optional<EnsembleSummary> ensemble;
  double chosen_time_step_s() const { return trials.empty() ? 0.0 : trials[chosen].time_step_s; }
};

// Simulates the robot under `options`, then at half, a quarter, ... of the step that used, until
// `search` is satisfied or its halvings run out. Stops early if a simulation diverges or the
// robot is invalid (no step converges then). With `recording`, every trial is recorded at its
// intervals and `recording` ends as the trial of `result` (the search keeps the last
// agreeing_halvings + 1 trials' recordings and the first's). Throws InputError for invalid options
// (any kind).
StepConvergence converge_time_step(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                   const LocomotionOptions& options, const StepConvergenceOptions& search,
                                   Recording* recording = nullptr);

}  // namespace evovox::locomotion
