#include "evovox/locomotion/ensemble.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "evovox/core/parallel_for.h"
#include "evovox/materials/input_error.h"

namespace evovox::locomotion {

namespace {
constexpr int kMaxMembers = 100000;
}

bool EnsembleOptions::IsValid(std::string* error) const {
  if (members < 1 || members > kMaxMembers) {
    if (error) *error = "members must lie in 1.." + std::to_string(kMaxMembers);
    return false;
  }
  if (!(velocity_jitter_m_per_s > 0.0 && velocity_jitter_m_per_s <= kMaxVelocityJitterMPerS)) {
    if (error) *error = "velocity_jitter_m_per_s must lie in (0, 1] m/s";
    return false;
  }
  if (threads < 0 || threads > 1024) {
    if (error) *error = "threads must lie in 0..1024";
    return false;
  }
  return true;
}

EnsembleSummary simulate_ensemble(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                  const LocomotionOptions& options, const EnsembleOptions& ensemble) {
  std::string error;
  if (!ensemble.IsValid(&error)) throw InputError("ensemble options: " + error);
  if (!options.IsValid(&error)) throw InputError("locomotion options: " + error);
  EnsembleSummary summary;
  summary.members.resize(static_cast<std::size_t>(ensemble.members));
  // Members are independent; each writes its own slot, so the order of work does not matter.
  // A member's error (found only when simulating) reaches the caller.
  core::parallel_for(summary.members.size(), ensemble.threads, [&](std::size_t k) {
    LocomotionOptions member = options;
    member.initial_velocity_jitter_m_per_s = ensemble.velocity_jitter_m_per_s;
    member.perturbation_seed = ensemble.first_seed + k;
    summary.members[k] = simulate_locomotion(phenotype, library, member, nullptr);
  });

  for (const LocomotionResult& r : summary.members) {
    if (!r.valid_robot) {
      ++summary.invalid;
    } else if (r.status == softbody::SimulationStatus::kDiverged) {
      ++summary.diverged;
    } else {
      summary.displacements_voxels.push_back(r.displacement_voxels);
    }
  }
  const std::vector<double>& d = summary.displacements_voxels;
  if (d.empty()) return summary;
  const double n = static_cast<double>(d.size());
  summary.mean_voxels = std::accumulate(d.begin(), d.end(), 0.0) / n;
  double squares = 0.0;
  for (double x : d) squares += (x - summary.mean_voxels) * (x - summary.mean_voxels);
  summary.standard_deviation_voxels = d.size() > 1 ? std::sqrt(squares / (n - 1.0)) : 0.0;
  const double half_width = 1.96 * summary.standard_deviation_voxels / std::sqrt(n);
  summary.mean_ci_low_voxels = summary.mean_voxels - half_width;
  summary.mean_ci_high_voxels = summary.mean_voxels + half_width;
  summary.median_voxels = core::median(d);
  summary.median_ci = core::bootstrap_median_ci(d);
  summary.min_voxels = *std::min_element(d.begin(), d.end());
  summary.max_voxels = *std::max_element(d.begin(), d.end());
  summary.relative_spread =
      summary.mean_voxels != 0.0 ? summary.standard_deviation_voxels / std::abs(summary.mean_voxels) : 0.0;
  return summary;
}

}  // namespace evovox::locomotion
