#include "evovox/locomotion/step_convergence.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <optional>

#include "evovox/materials/input_error.h"

namespace evovox::locomotion {

namespace {
// 2^10 of the starting step's cost for the finest run: beyond it a search is better done at a
// smaller starting --dt-fraction.
constexpr int kMaxHalvings = 10;
// Two-sided 95 % normal quantile: a change of ensemble means agrees when change + kZ95 standard
// errors is within the tolerance.
constexpr double kZ95 = 1.96;

// One number in a message: percent(0.02) is "2.00 %", seconds(1e-4) is "0.0001 s".
std::string printed(const char* format, double value) {
  char text[32];
  std::snprintf(text, sizeof text, format, value);
  return text;
}
std::string percent(double fraction) { return printed("%.2f %%", 100.0 * fraction); }
std::string seconds(double s) { return printed("%.4g s", s); }
}  // namespace

bool StepConvergenceOptions::IsValid(std::string* error) const {
  if (!(tolerance > 0.0 && tolerance <= 1.0)) {
    if (error) *error = "tolerance must lie in (0, 1] (a relative change; 0.02 is 2 %)";
    return false;
  }
  if (max_halvings < 1 || max_halvings > kMaxHalvings) {
    if (error) *error = "max_halvings must lie in 1.." + std::to_string(kMaxHalvings);
    return false;
  }
  if (agreeing_halvings < 1 || agreeing_halvings > max_halvings) {
    if (error) *error = "agreeing_halvings must lie in 1..max_halvings (" + std::to_string(max_halvings) + ")";
    return false;
  }
  if (ensemble && !ensemble->IsValid(error)) {
    if (error) *error = "ensemble: " + *error;
    return false;
  }
  // One member has no standard error, and its change would look certain.
  if (ensemble && ensemble->members < 2) {
    if (error) *error = "ensemble: members must be at least 2 for the search (a mean's standard error)";
    return false;
  }
  return true;
}

double relative_change_on_halving(double coarse_voxels, double fine_voxels) {
  const double scale = std::abs(fine_voxels);
  if (scale > 0.0) return std::abs(coarse_voxels - fine_voxels) / scale;
  return coarse_voxels == 0.0 ? 0.0 : 1.0;
}

StepConvergence converge_time_step(const VoxelLayout& phenotype, const MaterialLibrary& library,
                                   const LocomotionOptions& options, const StepConvergenceOptions& search,
                                   Recording* recording) {
  std::string error;
  if (!search.IsValid(&error)) throw InputError("time-step convergence options: " + error);
  if (!options.IsValid(&error)) throw InputError("locomotion options: " + error);
  StepConvergence out;
  LocomotionOptions trial_options = options;
  // The first trial (reported when none converges) and the last agreeing_halvings + 1 (the oldest
  // of which is the chosen one when the search converges): results and, if asked, recordings.
  struct Kept {
    LocomotionResult result;
    Recording recording;
    std::optional<EnsembleSummary> ensemble;
  };
  Kept first;
  std::deque<Kept> window;
  const auto finish = [&](const Kept& kept) {
    out.result = kept.result;
    out.ensemble = kept.ensemble;
    if (recording) *recording = kept.recording;
    return out;
  };
  // Consecutive halvings so far that stayed within the tolerance.
  int agreeing = 0;
  for (int k = 0; k <= search.max_halvings; ++k) {
    // Fixed steps of exactly 1/2^k of the first: the rule's cap (1/50 of an actuation period)
    // could otherwise keep a halved fraction from halving the step.
    if (k > 0) {
      trial_options.physics.fixed_time_step_s = out.trials.front().time_step_s / std::ldexp(1.0, k);
      window.emplace_back();  // references to the others stay valid (std::deque)
      if (window.size() > static_cast<std::size_t>(search.agreeing_halvings) + 1) window.pop_front();
    }
    Kept& kept = k == 0 ? first : window.back();
    if (recording) kept.recording = *recording;  // its intervals; simulate_locomotion clears the rest
    kept.result = simulate_locomotion(phenotype, library, trial_options, recording ? &kept.recording : nullptr);
    const LocomotionResult& result = kept.result;
    StepTrial trial;
    trial.time_step_s = result.time_step_s;
    trial.displacement_voxels = result.displacement_voxels;
    trial.status = result.status;
    trial.valid_robot = result.valid_robot;
    trial.compared_voxels = result.displacement_voxels;
    out.trials.push_back(trial);
    if (!result.valid_robot) {
      out.message = "no step converged: the robot is invalid (" + result.message + ")";
      return finish(first);
    }
    if (result.status != softbody::SimulationStatus::kCompleted) {
      out.message = "no step converged: the simulation at " + seconds(result.time_step_s) + " ended " +
                    std::string(softbody::to_string(result.status)) + " (" + result.message + ")";
      return finish(first);
    }
    if (search.ensemble) {
      kept.ensemble = simulate_ensemble(phenotype, library, trial_options, *search.ensemble);
      const EnsembleSummary& e = *kept.ensemble;
      StepTrial& t = out.trials.back();
      t.ensemble_mean_voxels = e.mean_voxels;
      t.ensemble_standard_error_voxels =
          e.standard_deviation_voxels / std::sqrt(static_cast<double>(e.displacements_voxels.size()));
      t.ensemble_relative_spread = e.relative_spread;
      t.compared_voxels = e.mean_voxels;
      // A member that diverged would leave the mean to the others: a numerical failure of the step.
      if (e.diverged > 0) {
        out.message = "no step converged: " + std::to_string(e.diverged) + " of " + std::to_string(e.members.size()) +
                      " ensemble runs at " + seconds(result.time_step_s) + " diverged";
        return finish(first);
      }
    }
    if (k == 0) continue;
    StepTrial& coarser = out.trials[out.trials.size() - 2];
    const StepTrial& finer = out.trials.back();
    coarser.change_on_halving = relative_change_on_halving(coarser.compared_voxels, finer.compared_voxels);
    // The members of two steps' ensembles part at their unstable moments, so the means are taken as
    // independent (pairing members by seed does not narrow the difference: docs/soft-robots.md).
    if (finer.compared_voxels != 0.0) {
      coarser.change_standard_error = std::hypot(coarser.ensemble_standard_error_voxels,
                                                 finer.ensemble_standard_error_voxels) /
                                      std::abs(finer.compared_voxels);
    }
    agreeing = coarser.change_on_halving + kZ95 * coarser.change_standard_error < search.tolerance ? agreeing + 1 : 0;
    if (agreeing == search.agreeing_halvings) {
      out.converged = true;
      out.chosen = out.trials.size() - 1 - static_cast<std::size_t>(search.agreeing_halvings);
      out.message = "converged: from " + seconds(out.chosen_time_step_s()) + ", " +
                    std::to_string(search.agreeing_halvings) + " halving(s) each changed the " +
                    (search.ensemble ? "ensemble's mean displacement" : "displacement") + " by less than " +
                    percent(search.tolerance);
      // The chosen trial is agreeing_halvings before the last: the first, or the window's oldest.
      return finish(out.chosen == 0 ? first : window.front());
    }
  }
  double largest = 0.0;
  for (const StepTrial& t : out.trials) largest = std::max(largest, t.change_on_halving);
  out.message = "no step converged in " + std::to_string(search.max_halvings) + " halvings (largest change " +
                percent(largest) + "; tolerance " + percent(search.tolerance) + "): ";
  if (!search.ensemble) {
    out.message += "the displacement is not a continuous function of the step here (a gait that tips or sticks and "
                   "slips); an ensemble's mean may converge where one run does not (--ensemble)";
    return finish(first);
  }
  // The finest agreeing_halvings halvings (the loop ran them all): do their means still move by
  // more than the tolerance, or by less but with intervals too wide to tell?
  const std::size_t from = out.trials.size() - 1 - static_cast<std::size_t>(search.agreeing_halvings);
  bool moving = false;
  double spread = 0.0;
  for (std::size_t i = from; i < out.trials.size(); ++i) {
    if (i + 1 < out.trials.size()) moving = moving || out.trials[i].change_on_halving >= search.tolerance;
    spread = std::max(spread, out.trials[i].ensemble_relative_spread);
  }
  if (moving) {
    out.message += "the ensemble's mean still changes by more than the tolerance at the finest halvings";
    return finish(first);
  }
  out.message += "the finest halvings change the ensemble's mean by less than the tolerance, but not with 95 % "
                 "confidence";
  // Members for which the difference of two equal means has a 95 % interval within the tolerance.
  const double needed = std::ceil(2.0 * std::pow(kZ95 * spread / search.tolerance, 2));
  if (needed > static_cast<double>(search.ensemble->members)) {
    out.message += " (with their spread of " + percent(spread) + ", that takes at least about " +
                   printed("%.0f", needed) + " members, not " + std::to_string(search.ensemble->members) + ")";
  }
  return finish(first);
}

}  // namespace evovox::locomotion
