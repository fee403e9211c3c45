#include "continuous_step.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include <ceres/ceres.h>
#include <glog/logging.h>
#include <nlopt.hpp>

namespace evovox::gradient {
namespace {

// The chain P(F x) with its pullback, and the bookkeeping every optimiser shares.
class Chain {
 public:
  Chain(const StepProblem& problem, long max_solves) : p_(problem), max_solves_(max_solves) {
    result.best_loss = std::numeric_limits<double>::infinity();
  }

  std::vector<double> physical(std::span<const double> x, std::vector<double>* filtered = nullptr) const {
    std::vector<double> f = p_.filter.apply(x);
    std::vector<double> out(f.size());
    for (std::size_t v = 0; v < f.size(); ++v) out[v] = std::clamp(p_.projection.value(f[v]), 0.0, 1.0);
    if (filtered) *filtered = std::move(f);
    return out;
  }
  // d / d x from d / d (physical) at x whose filtered values are `filtered`.
  std::vector<double> pullback(std::span<const double> g_physical, const std::vector<double>& filtered) const {
    std::vector<double> g(filtered.size());
    for (std::size_t v = 0; v < g.size(); ++v) g[v] = g_physical[v] * p_.projection.derivative(filtered[v]);
    return p_.filter.apply_transpose(g);
  }

  bool out_of_solves(long reserve = 0) const { return result.solves + reserve >= max_solves_; }

  // Evaluates at x; false when the evaluation failed (status recorded).
  bool evaluate(std::span<const double> x, bool derivatives, core::ContinuousEvaluation& e, std::vector<double>& filtered) {
    const std::vector<double> phys = physical(x, &filtered);
    last_design.assign(x.begin(), x.end());
    e = p_.evaluator.evaluate(phys, derivatives);
    result.solves += e.solves;
    if (!e.ok) {
      failure = "evaluation failed: " + e.status;
      failed = true;
      return false;
    }
    bool within = true;
    for (const auto& c : p_.constraints) within = within && c.value(phys) <= c.bound * (1.0 + 1e-9) + 1e-12;
    if (within && e.loss < result.best_loss) {
      result.best_loss = e.loss;
      result.best_design.assign(x.begin(), x.end());
      result.best_physical = phys;
      result.best_objectives = e.objectives;
    }
    if (p_.progress) p_.progress(result.solves, e.loss);
    return true;
  }

  const StepProblem& problem() const { return p_; }
  StepResult result;
  std::vector<double> last_design;  // x of the latest evaluation
  bool failed = false;
  std::string failure;

 private:
  const StepProblem& p_;
  long max_solves_;
};

struct NloptData {
  Chain* chain;
  nlopt::opt* opt;
  std::size_t constraint = 0;
};

double nlopt_objective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* d = static_cast<NloptData*>(data);
  core::ContinuousEvaluation e;
  std::vector<double> filtered;
  if (d->chain->out_of_solves() || !d->chain->evaluate(x, !grad.empty(), e, filtered)) {
    d->opt->force_stop();
    if (!grad.empty()) std::fill(grad.begin(), grad.end(), 0.0);
    return d->chain->result.best_loss;
  }
  if (!grad.empty()) grad = d->chain->pullback(e.gradient, filtered);
  return e.loss;
}

double nlopt_constraint(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* d = static_cast<NloptData*>(data);
  const core::LinearConstraint& c = d->chain->problem().constraints[d->constraint];
  std::vector<double> filtered;
  const std::vector<double> phys = d->chain->physical(x, &filtered);
  if (!grad.empty()) grad = d->chain->pullback(c.coefficients, filtered);
  // Scaled so that the tolerance is relative: by the bound, or by the largest coefficient
  // when the bound is near zero.
  double largest = 0.0;
  for (double a : c.coefficients) largest = std::max(largest, std::abs(a));
  const double scale = std::max({std::abs(c.bound), largest, 1e-300});
  for (double& g : grad) g /= scale;
  return (c.value(phys) - c.bound) / scale;
}

std::string nlopt_result_text(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "nlopt: success";
    case nlopt::STOPVAL_REACHED: return "nlopt: stop value reached";
    case nlopt::FTOL_REACHED: return "nlopt: relative loss change below tolerance";
    case nlopt::XTOL_REACHED: return "nlopt: design change below tolerance";
    case nlopt::MAXEVAL_REACHED: return "nlopt: solve budget of the step used";
    case nlopt::MAXTIME_REACHED: return "nlopt: time limit";
    case nlopt::FORCED_STOP: return "nlopt: stopped (solve budget of the step used)";
    case nlopt::ROUNDOFF_LIMITED: return "nlopt: round-off limited";
    default: return "nlopt: failure " + std::to_string(static_cast<int>(r));
  }
}

// One NLopt run from x with at most `max_evaluations` of its evaluations; the result code.
nlopt::result optimize_with_nlopt(Algorithm algorithm, Chain& chain, std::vector<double> x, long max_evaluations,
                                  double tolerance) {
  const nlopt::algorithm which = algorithm == Algorithm::kCcsaq   ? nlopt::LD_CCSAQ
                                 : algorithm == Algorithm::kSlsqp ? nlopt::LD_SLSQP
                                                                  : nlopt::LD_MMA;
  nlopt::opt opt(which, static_cast<unsigned>(x.size()));
  opt.set_lower_bounds(0.0);
  opt.set_upper_bounds(1.0);
  NloptData data{&chain, &opt};
  opt.set_min_objective(nlopt_objective, &data);
  std::vector<NloptData> constraint_data;
  constraint_data.reserve(chain.problem().constraints.size());
  for (std::size_t c = 0; c < chain.problem().constraints.size(); ++c) {
    constraint_data.push_back({&chain, &opt, c});
    opt.add_inequality_constraint(nlopt_constraint, &constraint_data.back(), 1e-8);
  }
  opt.set_maxeval(static_cast<int>(std::min<long>(max_evaluations, std::numeric_limits<int>::max())));
  opt.set_ftol_rel(tolerance);
  opt.set_xtol_rel(1e-8);
  double value = 0.0;
  nlopt::result r = nlopt::FAILURE;
  try {
    r = opt.optimize(x, value);
    chain.result.status = nlopt_result_text(r);
  } catch (const nlopt::forced_stop&) {
    r = nlopt::FORCED_STOP;
    chain.result.status = nlopt_result_text(r);
  } catch (const nlopt::roundoff_limited&) {
    r = nlopt::ROUNDOFF_LIMITED;
    chain.result.status = nlopt_result_text(r);
  } catch (const std::exception& e) {
    chain.result.status = std::string("nlopt: ") + e.what();
  }
  return r;
}

StepResult run_nlopt(Algorithm algorithm, Chain& chain, std::vector<double> x, long max_solves, double tolerance) {
  const nlopt::result r = optimize_with_nlopt(algorithm, chain, x, max_solves, tolerance);
  // NLopt's loss tolerance also ends a run whose iterates are all still outside the limits (a
  // loss nearly flat there, as for a target far beyond reach: one MMA step changed it by 8e-7
  // while the stiff fraction stood at 0.50 of 0.30 allowed). Such a stop found nothing to
  // return, so the step goes on from where it stopped, to its budget or a design change below
  // tolerance.
  const bool stopped_outside = r == nlopt::FTOL_REACHED && chain.result.best_design.empty() && !chain.failed;
  if (stopped_outside && !chain.out_of_solves()) {
    const std::string first = chain.result.status;
    optimize_with_nlopt(algorithm, chain, chain.last_design, max_solves - chain.result.solves, 0.0);
    chain.result.status += " (continued without the loss tolerance: " + first + " before any design within the limits)";
  }
  if (chain.failed) chain.result.status = chain.failure;
  if (chain.failed && chain.result.best_design.empty()) return chain.result;
  chain.result.ok = !chain.result.best_design.empty();
  if (!chain.result.ok) chain.result.status = "no point within the limits was found (" + chain.result.status + ")";
  return chain.result;
}

// Ceres: the residuals of the task's least-squares form, bounded to [0, 1].
class LeastSquaresCost : public ceres::CostFunction {
 public:
  LeastSquaresCost(Chain& chain, int residuals, int variables) : chain_(chain) {
    set_num_residuals(residuals);
    mutable_parameter_block_sizes()->push_back(variables);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (chain_.out_of_solves()) return false;
    const std::size_t n = static_cast<std::size_t>(parameter_block_sizes()[0]);
    const std::span<const double> x(parameters[0], n);
    core::ContinuousEvaluation e;
    std::vector<double> filtered;
    const bool derivatives = jacobians != nullptr && jacobians[0] != nullptr;
    if (!chain_.evaluate(x, derivatives, e, filtered)) return false;
    if (e.residuals.size() != static_cast<std::size_t>(num_residuals())) return false;
    std::copy(e.residuals.begin(), e.residuals.end(), residuals);
    if (derivatives) {
      for (int k = 0; k < num_residuals(); ++k) {
        const std::span<const double> row(e.jacobian.data() + static_cast<std::size_t>(k) * n, n);
        const std::vector<double> pulled = chain_.pullback(row, filtered);
        std::copy(pulled.begin(), pulled.end(), jacobians[0] + static_cast<std::size_t>(k) * n);
      }
    }
    return true;
  }

 private:
  Chain& chain_;
};

// Stops Ceres before the step's solves are used up: an iteration of the trust-region method
// evaluates the residuals at a trial point and, when it is accepted, the Jacobian there, so
// two solves stay in reserve (an evaluation refused for lack of solves would be a failure).
class BudgetCallback : public ceres::IterationCallback {
 public:
  explicit BudgetCallback(const Chain& chain) : chain_(chain) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return chain_.out_of_solves(2) ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const Chain& chain_;
};

StepResult run_ceres(Chain& chain, std::vector<double> x, long max_solves, double tolerance) {
  // Ceres logs through glog; its reasons reach the user through the summary instead.
  static std::once_flag quiet_logging;
  std::call_once(quiet_logging, [] {
    if (!google::IsGoogleLoggingInitialized()) google::InitGoogleLogging("evovox");
    FLAGS_minloglevel = google::GLOG_FATAL;
  });
  // One evaluation tells the number of residuals.
  core::ContinuousEvaluation probe;
  std::vector<double> filtered;
  if (!chain.evaluate(x, false, probe, filtered)) {
    chain.result.status = chain.failure;
    return chain.result;
  }
  if (probe.residuals.empty()) {
    chain.result.status = "the task has no least-squares form";
    return chain.result;
  }
  ceres::Problem problem;
  // Ceres owns the cost function.
  problem.AddResidualBlock(new LeastSquaresCost(chain, static_cast<int>(probe.residuals.size()), static_cast<int>(x.size())),
                           nullptr, x.data());
  for (int v = 0; v < static_cast<int>(x.size()); ++v) {
    problem.SetParameterLowerBound(x.data(), v, 0.0);
    problem.SetParameterUpperBound(x.data(), v, 1.0);
  }
  ceres::Solver::Options options;
  // Few residuals, many variables: the normal equations are small to factor (measured 2x faster
  // than DENSE_QR on the 40x10 beam).
  options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  options.max_num_iterations = static_cast<int>(std::min<long>(max_solves, 100000));
  options.function_tolerance = tolerance;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-10;
  options.num_threads = 1;  // the engine runs starts in parallel
  BudgetCallback budget(chain);
  options.callbacks.push_back(&budget);
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  // An evaluation refused for lack of solves ends Ceres with "evaluation failed": say why.
  chain.result.status = chain.failed            ? chain.failure
                        : chain.out_of_solves(2) ? "ceres: solve budget of the step used"
                                                 : "ceres: " + summary.message;
  chain.result.ok = !chain.result.best_design.empty();
  return chain.result;
}

}  // namespace

StepResult run_step(Algorithm algorithm, const StepProblem& problem, std::vector<double> x, long max_solves,
                    double relative_tolerance) {
  Chain chain(problem, max_solves);
  if (algorithm == Algorithm::kLeastSquares) return run_ceres(chain, std::move(x), max_solves, relative_tolerance);
  return run_nlopt(algorithm, chain, std::move(x), max_solves, relative_tolerance);
}

}  // namespace evovox::gradient
