#pragma once
// One robot simulated from many slightly different states. Some evolved gaits are unstable: they
// tip or bounce at some moment, and from there a difference of a few micrometres (a nudge, a
// different time step, gravity changed in the fifth digit) sends them elsewhere, so that how far
// they walk changes by several per cent and one run is one sample of a distribution. The ensemble
// nudges every voxel's velocity when actuation starts and gives that distribution; a narrow one
// says the single run is a measurement (docs/soft-robots.md, "Time-step convergence").

#include <cstdint>
#include <vector>

#include "evovox/core/statistics.h"
#include "evovox/locomotion/locomotion_task.h"

namespace evovox::locomotion {

struct EnsembleOptions {
  // Members; member k starts with velocities drawn by perturbation seed first_seed + k.
  int members = 16;
  std::uint64_t first_seed = 1;
  // Added to each component of every voxel's velocity when actuation starts, uniform in +-this
  // (m/s). 1 mm/s: a thirtieth of a walking robot's speed, far below what one could hold a printed
  // robot to, and large enough to survive the damping until a gait's unstable moments (1e-6 m/s
  // decays and leaves the gait as it was).
  double velocity_jitter_m_per_s = 1e-3;
  // Simulation threads (0 = every hardware thread); the result does not depend on it.
  int threads = 0;

  bool IsValid(std::string* error) const;
};

struct EnsembleSummary {
  std::vector<LocomotionResult> members;  // in seed order
  // Displacements (voxel lengths) of the members that completed as valid robots.
  std::vector<double> displacements_voxels;
  double mean_voxels = 0.0;
  double standard_deviation_voxels = 0.0;
  // 95 % interval of the mean, mean +- 1.96 sd / sqrt(n) (n >= 2).
  double mean_ci_low_voxels = 0.0, mean_ci_high_voxels = 0.0;
  double median_voxels = 0.0;
  core::ConfidenceInterval median_ci;  // bootstrap, 95 %
  double min_voxels = 0.0, max_voxels = 0.0;
  // Standard deviation / |mean|: how far one run is a measurement (below 1 %: deterministic for
  // practical purposes).
  double relative_spread = 0.0;
  int diverged = 0;  // members that diverged (not in the statistics)
  int invalid = 0;   // members refused by the robot rules (all or none, as the body is the same)
};

// Throws InputError for invalid options (either kind).
EnsembleSummary simulate_ensemble(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                  const LocomotionOptions& options, const EnsembleOptions& ensemble);

}  // namespace evovox::locomotion
