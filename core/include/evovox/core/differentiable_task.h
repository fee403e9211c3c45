#pragma once
// A task whose phenotype can be relaxed to continuous variables, for the gradient engines: one
// variable x_v in [0, 1] per design voxel, a loss with its gradient (and, for least squares,
// its residuals and their Jacobian), and linear constraints. At a design whose variables all sit
// on the task's discrete levels the relaxation is the phenotype itself: the loss there equals
// loss() of the discrete evaluation, so a gradient engine can polish with exact re-solves
// through the ordinary batch evaluator.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "evovox/core/task.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::core {

struct DesignSpace {
  GridSize grid;
  double voxel_size_m = 0.0;
  // Grid indices (VoxelLayout order) of the variables, ascending.
  std::vector<std::size_t> voxels;
  // A variable is discrete at k / (levels - 1), k = 0 .. levels - 1 (2: two materials).
  int levels = 2;
};

// Whether `value` breaks the limit `bound`, allowing the rounding of a sum of products: a limit
// equal to a design's own value (the all-soft part's mass, say) holds it.
inline bool exceeds_bound(double value, double bound) { return value > bound * (1.0 + 1e-12) + 1e-12; }

// sum_v coefficients[v] x_v <= bound: a stiff-material fraction, a mass.
struct LinearConstraint {
  std::string name;  // "stiff_fraction", "mass_kg"
  std::vector<double> coefficients;
  double bound = 0.0;
  double value(std::span<const double> x) const;
};

struct ContinuousEvaluation {
  bool ok = false;
  std::string status;  // why it failed, or "ok"
  double loss = 0.0;   // >= 0, smaller is better
  // d loss / d x_v, when derivatives were asked for.
  std::vector<double> gradient;
  // loss = sum_k residuals_k^2 (the least-squares form), and d residual_k / d x_v row-major
  // (residuals x variables) when derivatives were asked for. Tasks without one leave them empty.
  std::vector<double> residuals;
  std::vector<double> jacobian;
  // As in Evaluation, in the order of the task's description.
  std::vector<double> objectives;
  std::vector<double> measurements;
  int solves = 0;  // model evaluations this took (a modal solve each for resonance)
};

// How the discrete materials are relaxed: the SIMP exponent of the stiffness rule (1 is linear;
// 3 makes intermediate values inefficient, which drives designs towards the levels).
struct RelaxationOptions {
  double penalty = 3.0;
};

// One per thread: may hold a model and warm-start state.
class ContinuousEvaluator {
 public:
  virtual ~ContinuousEvaluator() = default;
  // x has one entry per design variable, each in [0, 1].
  virtual ContinuousEvaluation evaluate(std::span<const double> x, bool derivatives) = 0;
};

class DifferentiableTask : public Task {
 public:
  virtual DesignSpace design_space() const = 0;
  // Inequalities every design must meet (none by default).
  virtual std::vector<LinearConstraint> constraints() const { return {}; }
  virtual std::unique_ptr<ContinuousEvaluator> make_continuous_evaluator(const RelaxationOptions& options) const = 0;
  // The phenotype of a design, each variable taken at its nearest level.
  virtual VoxelLayout phenotype(std::span<const double> x) const = 0;
  // The design of a phenotype on the task's grid (its variables on the levels).
  virtual std::vector<double> design_of(const VoxelLayout& phenotype) const = 0;
  // The loss of a discrete evaluation: what evaluate() gives at phenotype(x) when x is on the
  // levels. Infinite for an invalid evaluation.
  virtual double loss(const Evaluation& evaluation) const = 0;
  // The least-squares residuals of a valid discrete evaluation (loss() = their sum of squares),
  // or empty when the task cannot give them from an evaluation alone.
  virtual std::vector<double> residuals(const Evaluation& evaluation) const {
    (void)evaluation;
    return {};
  }
};

}  // namespace evovox::core
