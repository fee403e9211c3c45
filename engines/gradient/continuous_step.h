#pragma once
// One continuous step of the gradient engine (private): minimise the task's loss over the
// design x in [0, 1]^n, where the evaluated (physical) design is P(F x) with F the density
// filter and P the projection, under the task's linear limits on P(F x), with NLopt or Ceres.

#include <functional>
#include <string>
#include <vector>

#include "evovox/core/differentiable_task.h"
#include "evovox/gradient/design_filter.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/gradient/projection.h"

namespace evovox::gradient {

struct StepProblem {
  const core::DesignSpace& space;
  const DesignFilter& filter;
  const std::vector<core::LinearConstraint>& constraints;
  core::ContinuousEvaluator& evaluator;
  Projection projection;
  const std::function<void(long, double)>& progress;
};

struct StepResult {
  bool ok = false;
  std::string status;  // how the optimiser ended, in its words
  long solves = 0;
  // The best feasible point seen (the lowest loss among points within the limits).
  double best_loss = 0.0;
  std::vector<double> best_design;    // x
  std::vector<double> best_physical;  // P(F x)
  std::vector<double> best_objectives;
};

// At most `max_solves` evaluations; ends earlier when the loss changes by less than
// `relative_tolerance` between iterations.
StepResult run_step(Algorithm algorithm, const StepProblem& problem, std::vector<double> x, long max_solves,
                    double relative_tolerance);

}  // namespace evovox::gradient
