#pragma once
// Gradient-based design over any core::DifferentiableTask: from each start, a continuous
// optimum (linear material rule, filtered), then continuation towards a 0/1 design (SIMP
// penalty, Heaviside projection of rising sharpness), a threshold to the task's levels, and a
// discrete polish of single-voxel changes with exact re-solves through the batch evaluator.
// The continuous steps use NLopt (MMA, CCSAQ, SLSQP) or Ceres' bounded least squares. The
// engine knows designs, losses and gradients; never a finite element.
//
// Deterministic: each start runs on its own evaluator, so a run's course does not depend on
// the number of threads; starts are independent, so a checkpoint after any of them resumes
// exactly.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evovox/core/batch_evaluator.h"
#include "evovox/core/differentiable_task.h"
#include "evovox/core/enum_names.h"
#include "evovox/gradient/remote_starts.h"

namespace evovox::gradient {

enum class Algorithm {
  kMma,           // NLopt LD_MMA, Svanberg's method of moving asymptotes (the default)
  kCcsaq,         // NLopt LD_CCSAQ, conservative convex separable quadratic approximations
  kSlsqp,         // NLopt LD_SLSQP, sequential quadratic programming (dense; small designs)
  kLeastSquares,  // Ceres: bounded trust-region least squares on the residuals
};

// The discrete polish's moves.
enum class PolishMoves {
  kSingle,  // single-level changes of one voxel, ranked by the gradient
  kPairs,   // then, at a single-change optimum, pairs of changes (see GradientOptions::polish)
};

}  // namespace evovox::gradient

template <>
struct evovox::core::EnumNames<evovox::gradient::Algorithm> {
  using A = evovox::gradient::Algorithm;
  static constexpr std::array<std::pair<A, std::string_view>, 4> pairs{
      {{A::kMma, "mma"}, {A::kCcsaq, "ccsaq"}, {A::kSlsqp, "slsqp"}, {A::kLeastSquares, "lsq"}}};
};

template <>
struct evovox::core::EnumNames<evovox::gradient::PolishMoves> {
  using P = evovox::gradient::PolishMoves;
  static constexpr std::array<std::pair<P, std::string_view>, 2> pairs{{{P::kSingle, "single"}, {P::kPairs, "pairs"}}};
};

namespace evovox::gradient {

struct GradientOptions {
  Algorithm algorithm = Algorithm::kMma;
  // Independent starts: the first from the uniform middle design (or the given initial design),
  // the others from random smooth designs drawn from `seed`.
  int starts = 4;
  std::uint64_t seed = 1;
  // Modal solves (task evaluations) for the whole run, starts and polish together; a run stops
  // where it is when they are used up.
  long budget = 2000;
  // Shares of the budget kept for the discrete polish and for a last continuous step from the
  // printable result (which makes the reported continuous optimum one the printable layout is
  // compared with fairly: it starts there, so it is never worse).
  double polish_share = 0.25;
  double refine_share = 0.1;
  // Density filter radius in voxel edges (<= 1: none).
  double filter_radius = 1.5;
  // SIMP exponent of the continuation steps (the continuous optimum uses 1, linear).
  double penalty = 3.0;
  // Heaviside sharpness of each continuation step after the continuous optimum.
  std::vector<double> betas{1.0, 2.0, 4.0, 8.0, 16.0};
  double eta = 0.5;
  // A step ends when the loss changes by less than this, relatively, or after its share of
  // solves. Not before a design within the limits has been seen: a loss nearly flat outside
  // them would otherwise end a step with nothing to return.
  double relative_tolerance = 1e-6;
  // The polish evaluates this many single-voxel candidates at a time (best predicted first) and
  // stops after `polish_rounds_without_gain` batches without improvement.
  int polish_batch = 8;
  int polish_rounds_without_gain = 6;
  // kPairs: when no single change ranked by the gradient improves and the polish has a solve
  // left for every single change (plus a pair round), solve them all: the best improving one is
  // taken, or, if none improves, pairs of them are ranked by the least-squares model of the
  // task's residuals |r + d_a + d_b|^2 (each d exact) and tried in the same batches and rounds;
  // then single changes again. Tasks without residuals, and runs short of solves, polish as
  // kSingle does, so the default budget's results do not depend on this.
  PolishMoves polish = PolishMoves::kPairs;

  // The smallest budget that holds the starts: every start's continuous step and each of its
  // continuation steps take at least kMinSolvesPerStep solves (more than the starts' share of a
  // small budget), and each start's threshold one more; the polish and the refinement take only
  // what is left. IsValid refuses a smaller budget, so that no run uses more solves than its
  // budget.
  long minimum_budget() const;

  bool IsValid(std::string* error) const;
};

// The fewest solves a continuous step (the first of a start, or a continuation step) is given.
inline constexpr long kMinSolvesPerStep = 5;

enum class Termination {
  kConverged,        // every step met its tolerance and the polish found no better change
  kBudgetExhausted,  // stopped at the solve budget
  kFailed,           // no start produced a valid design
};
std::string_view to_string(Termination termination);

// One start's course.
struct StartRecord {
  int start = 0;
  double continuous_loss = 0.0;  // loss of the continuous optimum (linear rule, filtered)
  std::vector<double> continuous_design;      // physical (filtered) variables there
  std::vector<double> continuous_objectives;  // the task's objectives there
  double projected_loss = 0.0;   // after continuation (penalised, projected)
  double discrete_loss = 0.0;    // its threshold, exactly evaluated
  std::vector<double> discrete_design;
  long solves = 0;
  std::string status;  // how the continuous steps ended (NLopt's or Ceres' words)
};

struct GradientSummary {
  Termination termination = Termination::kFailed;
  std::string message;
  std::string algorithm;  // what was used
  std::vector<StartRecord> starts;
  int best_start = -1;               // of the best continuous optimum among the starts
  int polished_start = -1;           // whose discrete design was polished (when not the initial one)
  bool polished_initial = false;     // the initial design itself (on the levels) was the best to polish
  // The best continuous optimum found (linear rule, no filter): the best start's, the one
  // refined from the printable layout when lower, or the printable layout itself when neither
  // is below it, so that best_continuous_loss <= final_loss always.
  double best_continuous_loss = 0.0;
  std::vector<double> continuous_design;  // physical variables
  std::vector<double> continuous_objectives;
  std::string continuous_source;          // "start 2", "refined from the printable layout", ...
  double thresholded_loss = 0.0;     // the polished start's threshold, before the polish
  double final_loss = 0.0;           // the printable result
  int polish_changes = 0;            // voxels changed by the polish
  int polish_pairs = 0;              // of them, changes made two at a time
  int polish_exact_passes = 0;       // times every single change was solved (kPairs, budget allowing)
  long solves = 0;                   // every task evaluation, cache hits not counted
  double seconds = 0.0;
  std::vector<double> final_design;
  core::Evaluation final_evaluation;
  nlohmann::json to_json() const;
};

class GradientDesign {
 public:
  // `initial` (optional): the first start's design (the hybrid method's NEAT result).
  GradientDesign(const core::DifferentiableTask& task, core::BatchEvaluator& evaluator, GradientOptions options,
                 std::optional<std::vector<double>> initial = std::nullopt);

  // Called after every solve with the solves so far and the best loss seen (may come from
  // several threads, one at a time).
  using ProgressCallback = std::function<void(long solves, double best_loss)>;
  // Called after each start finishes, with the state to checkpoint.
  using CheckpointCallback = std::function<void(const nlohmann::json& checkpoint)>;

  GradientSummary run(const ProgressCallback& progress = {}, const CheckpointCallback& checkpoint = {});

  // The finished starts; restore() takes them back so run() only does the rest.
  nlohmann::json checkpoint() const;
  void restore(const nlohmann::json& doc, const std::string& origin);

  // Starts shared with other processes (nullptr: none). Their slots take pending starts beside
  // this process's threads; the result does not change.
  void set_remote_starts(RemoteStarts* remote) { remote_ = remote; }
  // A worker process's side: runs the start a RemoteStarts request names (sent by run() of a
  // GradientDesign with the same task and options; budget and seed may differ) and returns its
  // reply. Thread-safe.
  std::string serve_start(const std::string& request) const;

 private:
  StartRecord run_start(int start, std::vector<double> x, const ProgressCallback& progress, long start_budget) const;
  long start_budget() const;
  void run_pending_starts(const std::vector<int>& pending, const ProgressCallback& counted,
                          const std::function<void(StartRecord&&)>& finish);
  StartRecord parse_start(const nlohmann::json& s, const std::string& origin, const std::string& at) const;
  std::vector<double> start_design(int start) const;

  const core::DifferentiableTask& task_;
  core::BatchEvaluator& evaluator_;
  GradientOptions options_;
  std::optional<std::vector<double>> initial_;
  core::DesignSpace space_;
  std::vector<core::LinearConstraint> constraints_;
  std::vector<std::optional<StartRecord>> finished_;
  RemoteStarts* remote_ = nullptr;
};

}  // namespace evovox::gradient
