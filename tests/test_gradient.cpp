// Gradient design: the filter and projection, the resonance task's continuous relaxation
// (gradient, residuals, bands, clusters) against finite differences, and the engine itself
// (reaching a reachable profile, limits, bands, determinism, exact resume, least squares, the
// pair polish).

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <numbers>
#include <random>

#include "evovox/core/evaluation_pool.h"
#include "evovox/fem/mac.h"
#include "evovox/gradient/design_filter.h"
#include "evovox/gradient/gradient_design.h"
#include "evovox/gradient/projection.h"
#include "evovox/materials/input_error.h"
#include "evovox/resonance/resonance_task.h"
#include "support/layouts.h"

namespace evovox::gradient {
namespace {

using resonance::ResonanceSetup;
using resonance::ResonanceTask;

std::vector<double> random_vector(std::size_t n, unsigned seed, double lo = 0.0, double hi = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<double> x(n);
  for (double& v : x) v = u(rng);
  return x;
}

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// ---- Filter and projection -------------------------------------------------------------

struct FilterCase {
  GridSize grid;
  double radius;
  double empty_fraction;
};

class FilterSweep : public ::testing::TestWithParam<FilterCase> {};

TEST_P(FilterSweep, IsAnAverageAndItsTransposeIsTheAdjoint) {
  const FilterCase c = GetParam();
  const VoxelLayout envelope = test::random_layout(c.grid, 3, {1, c.empty_fraction});
  core::DesignSpace space;
  space.grid = c.grid;
  for (std::size_t g = 0; g < envelope.materials().size(); ++g) {
    if (envelope.materials()[g] != kEmptyVoxel) space.voxels.push_back(g);
  }
  const DesignFilter filter(space, c.radius);
  const std::size_t n = space.voxels.size();
  // A constant design stays constant (rows are normalised weights).
  for (double v : filter.apply(std::vector<double>(n, 0.37))) EXPECT_NEAR(v, 0.37, 1e-14);
  // <F x, y> = <x, F^T y>.
  const auto x = random_vector(n, 1), y = random_vector(n, 2);
  EXPECT_NEAR(dot(filter.apply(x), y), dot(x, filter.apply_transpose(y)), 1e-12 * n);
  // Values stay within the inputs' range, and a radius of 1 or less changes nothing.
  for (double v : filter.apply(x)) {
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 1.0);
  }
  if (c.radius <= 1.0) {
    EXPECT_EQ(filter.apply(x), x);
  }
}

INSTANTIATE_TEST_SUITE_P(Grids, FilterSweep,
                         ::testing::Values(FilterCase{{12, 3, 1}, 1.5, 0.0}, FilterCase{{12, 3, 1}, 0.0, 0.0},
                                           FilterCase{{9, 5, 1}, 2.5, 0.3}, FilterCase{{6, 4, 3}, 1.5, 0.0},
                                           FilterCase{{6, 4, 3}, 2.2, 0.25}));

TEST(Projection, MapsTheEndsToThemselvesAndHasTheRightSlope) {
  for (double beta : {0.0, 1.0, 8.0, 32.0}) {
    const Projection p{beta, 0.5};
    EXPECT_NEAR(p.value(0.0), 0.0, 1e-15);
    EXPECT_NEAR(p.value(1.0), 1.0, 1e-15);
    for (double x : {0.1, 0.45, 0.5, 0.8}) {
      const double h = 1e-6;
      EXPECT_NEAR(p.derivative(x), (p.value(x + h) - p.value(x - h)) / (2 * h), 1e-6 * std::max(1.0, beta));
    }
  }
  const Projection identity{0.0, 0.5}, sharp{16.0, 0.5};
  EXPECT_DOUBLE_EQ(identity.value(0.3), 0.3);
  EXPECT_GT(sharp.value(0.6), 0.9);  // sharp: near 0/1 away from eta
}

// ---- The resonance task's relaxation ---------------------------------------------------

ResonanceSetup beam_setup(GridSize grid, MaterialLibrary library, int modes) {
  ResonanceSetup s;
  s.envelope = VoxelLayout(grid, 1e-3, MaterialIndex{1});
  s.library = std::move(library);
  s.modal.mode_count = modes;
  s.targets_hz.assign(static_cast<std::size_t>(modes), 1.0);
  return s;
}

// Targets reachable exactly: the frequencies of a random discrete layout.
ResonanceSetup reachable_setup(unsigned seed) {
  ResonanceSetup s = beam_setup({12, 3, 1}, MaterialLibrary::builtin("paper-two"), 4);
  ResonanceTask probe(s);
  const VoxelLayout truth = test::random_layout({12, 3, 1}, seed, {2});
  const core::Evaluation e = probe.make_evaluator()->evaluate(truth);
  EXPECT_TRUE(e.valid);
  s.targets_hz = e.measurements;
  return s;
}

// Central differences with Richardson extrapolation (error O(h^4)) of f along variable v.
template <typename F>
double richardson(F&& f, std::vector<double> x, std::size_t v, double h) {
  auto central = [&](double step) {
    std::vector<double> a = x, b = x;
    a[v] += step;
    b[v] -= step;
    return (f(a) - f(b)) / (2 * step);
  };
  return (4 * central(h / 2) - central(h)) / 3;
}

struct RelaxationCase {
  std::string library;
  int modes;
  double penalty;
  bool bands;
  resonance::ModeMatching matching = resonance::ModeMatching::kSorted;
};

class RelaxationSweep : public ::testing::TestWithParam<RelaxationCase> {};

TEST_P(RelaxationSweep, GradientAndJacobianMatchFiniteDifferences) {
  const RelaxationCase c = GetParam();
  ResonanceSetup s = beam_setup({10, 3, 1}, MaterialLibrary::builtin(c.library), c.modes);
  s.matching = c.matching;
  ResonanceTask probe(s);
  std::vector<double> design = random_vector(30, 7, 0.2, 0.8);
  auto pre = probe.make_continuous_evaluator({c.penalty})->evaluate(design, false);
  ASSERT_TRUE(pre.ok) << pre.status;
  // Targets 5 % off the design's frequencies, so every error term is alive.
  for (int i = 0; i < c.modes; ++i) s.targets_hz[static_cast<std::size_t>(i)] = pre.measurements[static_cast<std::size_t>(i)] * (i % 2 ? 1.05 : 0.96);
  if (c.bands) s.bands = {{pre.measurements[1] * 0.97, pre.measurements[1] * 1.05}};  // mode 2 inside, off-centre
  const ResonanceTask task(s);
  auto evaluator = task.make_continuous_evaluator({c.penalty});
  const core::ContinuousEvaluation at = evaluator->evaluate(design, true);
  ASSERT_TRUE(at.ok);
  // Least-squares form: sum r^2 = loss.
  double sum = 0.0;
  for (double r : at.residuals) sum += r * r;
  EXPECT_NEAR(sum, at.loss, 1e-12 * at.loss);
  if (c.bands) {
    EXPECT_GT(at.loss, task.objective().weighted_squared_error(at.objectives));
  }
  // Tight shapes for the differences (the evaluator's own are tight enough for the gradient).
  auto loss = [&](const std::vector<double>& x) { return evaluator->evaluate(x, false).loss; };
  const std::size_t rows = at.residuals.size();
  for (std::size_t v : {0u, 7u, 16u, 29u}) {
    const double fd = richardson(loss, design, v, 0.01);
    EXPECT_NEAR(at.gradient[v], fd, 2e-5 * std::abs(fd) + 1e-9 * at.loss) << "variable " << v;
    for (std::size_t k = 0; k < rows; ++k) {
      auto residual = [&](const std::vector<double>& x) { return evaluator->evaluate(x, false).residuals[k]; };
      const double fdr = richardson(residual, design, v, 0.01);
      EXPECT_NEAR(at.jacobian[k * 30 + v], fdr, 2e-5 * std::abs(fdr) + 1e-9) << "residual " << k << " variable " << v;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Libraries, RelaxationSweep,
                         ::testing::Values(RelaxationCase{"paper-two", 4, 1.0, false}, RelaxationCase{"paper-two", 4, 3.0, false},
                                           RelaxationCase{"paper-two", 3, 3.0, true},
                                           RelaxationCase{"paper-ten", 3, 1.0, false},
                                           RelaxationCase{"paper-two", 4, 3.0, false, resonance::ModeMatching::kShape}));

// Mode tracking by shape: each target follows the solved mode most like its reference mode.
class ShapeMatching : public ::testing::TestWithParam<unsigned> {};

TEST_P(ShapeMatching, TargetsFollowTheirReferenceModes) {
  ResonanceSetup s = beam_setup({12, 3, 1}, MaterialLibrary::builtin("paper-two"), 4);
  s.matching = resonance::ModeMatching::kShape;
  const ResonanceTask task(s);
  EXPECT_EQ(task.solved_modes(), 8);
  fem::ModalOptions options;
  options.mode_count = 8;
  fem::ModalModel model(s.envelope, s.library, s.mesh, s.conditions, options);
  // On the reference itself (all stiff) every target keeps its own mode.
  VoxelLayout stiff = s.envelope;
  for (auto& m : stiff.materials()) m = 2;
  const std::vector<int> identity = task.mode_order(model.solve(stiff));
  for (int k = 0; k < 8; ++k) EXPECT_EQ(identity[static_cast<std::size_t>(k)], k);
  // On a random layout the order is a permutation whose target part holds the most alike pair,
  // and the evaluation reports the frequencies of the matched modes.
  const VoxelLayout layout = test::random_layout({12, 3, 1}, GetParam(), {2});
  const fem::ModalResult modes = model.solve(layout);
  ASSERT_TRUE(modes.ok());
  const std::vector<int> order = task.mode_order(modes);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int k = 0; k < 8; ++k) EXPECT_EQ(sorted[static_cast<std::size_t>(k)], k);
  fem::ModalResult reference_modes = model.solve(stiff);
  const Eigen::MatrixXd mac = fem::modal_assurance_criterion(reference_modes.mode_shapes.leftCols(4), modes.mode_shapes);
  Eigen::Index best_i = 0, best_k = 0;
  mac.maxCoeff(&best_i, &best_k);
  EXPECT_EQ(order[static_cast<std::size_t>(best_i)], best_k);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_GT(mac(static_cast<Eigen::Index>(i), order[i]), 0.5) << "target " << i;
  ResonanceSetup with_targets = s;
  with_targets.targets_hz = {1000.0, 5000.0, 9000.0, 15000.0};
  const ResonanceTask targeted(with_targets);
  const core::Evaluation e = targeted.make_evaluator()->evaluate(layout);
  ASSERT_TRUE(e.valid);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(e.measurements[i], modes.frequencies_hz[static_cast<std::size_t>(order[i])], 1e-6 * e.measurements[i]);
}

INSTANTIATE_TEST_SUITE_P(Layouts, ShapeMatching, ::testing::Values(1u, 2u, 3u, 4u, 5u, 6u));

TEST(Relaxation, DiscreteDesignsAreThePhenotypes) {
  const ResonanceTask task(reachable_setup(5));
  const VoxelLayout layout = test::random_layout({12, 3, 1}, 11, {2});
  const std::vector<double> x = task.design_of(layout);
  EXPECT_EQ(task.phenotype(x).materials(), layout.materials());
  const core::Evaluation exact = task.make_evaluator()->evaluate(layout);
  for (double penalty : {1.0, 3.0}) {
    const core::ContinuousEvaluation relaxed = task.make_continuous_evaluator({penalty})->evaluate(x, false);
    ASSERT_TRUE(relaxed.ok);
    EXPECT_NEAR(relaxed.loss, task.loss(exact), 1e-7 * task.loss(exact));
  }
}

// A square section's bending pairs are repeated eigenvalues: each eigenvalue of a pair has a
// kink along a symmetry-breaking change, the cluster mean the loss uses has none.
TEST(Relaxation, RepeatedPairsGiveADifferentiableLoss) {
  ResonanceSetup s = beam_setup({8, 2, 2}, MaterialLibrary::builtin("paper-two"), 2);
  ResonanceTask probe(s);
  const std::vector<double> uniform(32, 0.5);
  const auto base = probe.make_continuous_evaluator({1.0})->evaluate(uniform, false);
  ASSERT_TRUE(base.ok);
  ASSERT_NEAR(base.measurements[0], base.measurements[1], 1e-6 * base.measurements[0]);  // the first bending pair
  s.targets_hz = {base.measurements[0] * 0.9, base.measurements[1] * 1.2};
  const ResonanceTask task(s);
  auto evaluator = task.make_continuous_evaluator({1.0});
  // Stiffen one corner column (y = 0, z = 0): the principal axes turn to the diagonals and the
  // pair splits at first order.
  std::vector<double> direction(32, 0.0);
  for (std::size_t v = 0; v < 32; ++v) {
    const std::size_t y = (v / 8) % 2, z = v / 16;
    if (y == 0 && z == 0) direction[v] = 1.0;
  }
  auto at = [&](double t) {
    std::vector<double> x = uniform;
    for (std::size_t v = 0; v < 32; ++v) x[v] += t * direction[v];
    return evaluator->evaluate(x, false);
  };
  // One-sided slopes at steps h and h / 10: at a kink their difference stays, on a
  // differentiable function it shrinks with the step.
  const auto zero = at(0.0);
  struct Slopes {
    double frequency_jump, loss_jump, loss_central;
  };
  auto slopes = [&](double h) {
    const auto plus = at(h), minus = at(-h);
    const double f_right = (plus.measurements[0] - zero.measurements[0]) / h;
    const double f_left = (zero.measurements[0] - minus.measurements[0]) / h;
    const double l_right = (plus.loss - zero.loss) / h, l_left = (zero.loss - minus.loss) / h;
    return Slopes{std::abs(f_right - f_left), std::abs(l_right - l_left), 0.5 * (l_right + l_left)};
  };
  const Slopes coarse = slopes(1e-4), fine = slopes(1e-5);
  // The raw lowest frequency has a kink: the jump in slope does not shrink.
  EXPECT_GT(fine.frequency_jump, 0.5 * coarse.frequency_jump);
  EXPECT_GT(fine.frequency_jump, 1.0);  // Hz per unit of design change
  // The loss has none, and its gradient gives the slope.
  EXPECT_LT(fine.loss_jump, 0.2 * coarse.loss_jump + 1e-9);
  const auto with_gradient = evaluator->evaluate(uniform, true);
  EXPECT_NEAR(dot(with_gradient.gradient, direction), fine.loss_central, 0.01 * std::abs(fine.loss_central) + 1e-6);
}

// ---- The engine ------------------------------------------------------------------------

GradientOptions quick_options(long budget = 400) {
  GradientOptions o;
  o.budget = budget;
  o.starts = 2;
  o.filter_radius = 1.0;
  return o;
}

TEST(GradientDesign, ReachesAReachableProfileWithAPrintableLayout) {
  const ResonanceTask task(reachable_setup(5));
  core::EvaluationPool pool(task, 2);
  GradientDesign design(task, pool, quick_options());
  const GradientSummary s = design.run();
  ASSERT_NE(s.termination, Termination::kFailed) << s.message;
  // From the uniform middle design's error to well below it, within the budget.
  const double start_loss = task.make_continuous_evaluator({1.0})->evaluate(std::vector<double>(36, 0.5), false).loss;
  EXPECT_LT(s.final_loss, 0.05 * start_loss) << s.message;
  EXPECT_LE(s.solves, 400);
  // Printable: the envelope filled with library materials only, and the reported evaluation is
  // the ordinary evaluator's.
  const VoxelLayout layout = task.phenotype(s.final_design);
  for (MaterialIndex m : layout.materials()) EXPECT_TRUE(m == 1 || m == 2);
  const core::Evaluation again = task.make_evaluator()->evaluate(layout);
  EXPECT_EQ(again.fitness, s.final_evaluation.fitness);
  EXPECT_LE(s.final_loss, s.thresholded_loss);
  ASSERT_EQ(s.starts.size(), 2u);
  EXPECT_GT(s.starts[0].solves, 0);
}

TEST(GradientDesign, SameResultWithOneOrTwoThreadsAndAfterResume) {
  const ResonanceTask task(reachable_setup(8));
  core::EvaluationPool one(task, 1), two(task, 2);
  const GradientSummary a = GradientDesign(task, one, quick_options(300)).run();
  const GradientSummary b = GradientDesign(task, two, quick_options(300)).run();
  EXPECT_EQ(a.final_design, b.final_design);
  EXPECT_EQ(a.final_loss, b.final_loss);
  EXPECT_EQ(a.solves, b.solves);
  // Interrupted after its first start, then resumed from that checkpoint in a new engine.
  nlohmann::json first_checkpoint;
  core::EvaluationPool third(task, 1);
  GradientDesign interrupted(task, third, quick_options(300));
  interrupted.run({}, [&](const nlohmann::json& c) {
    if (first_checkpoint.is_null()) first_checkpoint = c;
  });
  ASSERT_EQ(first_checkpoint["finished_starts"].size(), 1u);
  core::EvaluationPool fourth(task, 2);
  GradientDesign resumed(task, fourth, quick_options(300));
  resumed.restore(nlohmann::json::parse(first_checkpoint.dump()), "checkpoint.json");
  const GradientSummary c = resumed.run();
  EXPECT_EQ(c.final_design, a.final_design);
  EXPECT_EQ(c.final_loss, a.final_loss);
}

// Starts run elsewhere (here: another engine of the same task on a thread of its own, through
// the same request and reply bytes an MPI worker rank gets) give the single-process result.
class StartsOnAThread final : public RemoteStarts {
 public:
  explicit StartsOnAThread(const GradientDesign& worker) : worker_(worker) {}
  int count() const override { return 1; }
  int idle() const override { return busy_ ? 0 : 1; }
  void start(int start, const std::string& request) override {
    busy_ = true;
    started_.push_back(start);
    reply_ = std::async(std::launch::async, [this, request]() { return worker_.serve_start(request); });
  }
  bool poll(int* start, std::string* reply) override {
    if (!busy_ || reply_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
    *start = started_.back();
    *reply = reply_.get();
    busy_ = false;
    return true;
  }
  const std::vector<int>& started() const { return started_; }

 private:
  const GradientDesign& worker_;
  bool busy_ = false;
  std::vector<int> started_;
  std::future<std::string> reply_;
};

TEST(GradientDesign, StartsSharedWithAnotherEngineGiveTheSameResult) {
  const ResonanceTask task(reachable_setup(8));
  core::EvaluationPool one(task, 1);
  GradientOptions options = quick_options(300);
  options.starts = 4;
  const GradientSummary alone = GradientDesign(task, one, options).run();
  core::EvaluationPool local(task, 1), worker_pool(task, 1);
  // The worker's engine is built with another budget and seed: the requests carry both.
  GradientOptions worker_options = options;
  worker_options.budget = 200;
  worker_options.seed = 99;
  const GradientDesign worker(task, worker_pool, worker_options);
  StartsOnAThread remote(worker);
  GradientDesign shared(task, local, options);
  shared.set_remote_starts(&remote);
  const GradientSummary s = shared.run();
  EXPECT_FALSE(remote.started().empty());
  EXPECT_EQ(s.final_design, alone.final_design);
  EXPECT_EQ(s.final_loss, alone.final_loss);
  EXPECT_EQ(s.solves, alone.solves);
  ASSERT_EQ(s.starts.size(), alone.starts.size());
  for (std::size_t k = 0; k < s.starts.size(); ++k) {
    EXPECT_EQ(s.starts[k].continuous_design, alone.starts[k].continuous_design) << "start " << k;
    EXPECT_EQ(s.starts[k].discrete_loss, alone.starts[k].discrete_loss) << "start " << k;
  }
}

TEST(GradientDesign, KeepsTheStiffFractionLimit) {
  ResonanceSetup s = reachable_setup(5);
  const ResonanceTask free_task(s);
  core::EvaluationPool pool(free_task, 2);
  const GradientSummary free_run = GradientDesign(free_task, pool, quick_options()).run();
  const double free_fraction = free_task.stiff_fraction(free_task.phenotype(free_run.final_design));
  ASSERT_GT(free_fraction, 0.2);
  s.max_stiff_fraction = free_fraction - 0.15;
  const ResonanceTask task(s);
  core::EvaluationPool limited(task, 2);
  const GradientSummary run = GradientDesign(task, limited, quick_options()).run();
  ASSERT_NE(run.termination, Termination::kFailed) << run.message;
  EXPECT_LE(task.stiff_fraction(task.phenotype(run.final_design)), *s.max_stiff_fraction + 1e-12);
  EXPECT_TRUE(run.final_evaluation.valid);
  // The evolutionary side: beyond the limit is invalid, with the reason.
  VoxelLayout stiff = s.envelope;
  for (auto& m : stiff.materials()) m = 2;
  const core::Evaluation e = task.make_evaluator()->evaluate(stiff);
  EXPECT_FALSE(e.valid);
  EXPECT_NE(e.status.find("stiff fraction"), std::string::npos);
}

// A target far beyond reach (1e10 Hz) makes the loss (f / t - 1)^2 nearly flat, so
// NLopt's relative loss tolerance stopped MMA after one step, still outside the limit, and
// every start failed ("no start produced a design"). The steps now go on until a design is
// within it; the run then raises the frequency as far as the limit allows.
TEST(GradientDesign, AFlatLossOutsideTheLimitsStillEndsWithinThem) {
  ResonanceSetup s = beam_setup({12, 3, 1}, MaterialLibrary::builtin("paper-two"), 1);
  s.targets_hz = {1e10};
  s.max_stiff_fraction = 0.3;
  const ResonanceTask task(s);
  core::EvaluationPool pool(task, 2);
  const GradientSummary run = GradientDesign(task, pool, quick_options()).run();
  ASSERT_NE(run.termination, Termination::kFailed) << run.message;
  for (const StartRecord& start : run.starts) EXPECT_FALSE(start.discrete_design.empty()) << start.status;
  const VoxelLayout layout = task.phenotype(run.final_design);
  EXPECT_LE(task.stiff_fraction(layout), 0.3 + 1e-12);
  ASSERT_TRUE(run.final_evaluation.valid);
  // Stiff voxels placed, not only the limit met: above the all-soft beam's frequency.
  VoxelLayout soft = s.envelope;
  for (auto& m : soft.materials()) m = 1;
  const core::Evaluation all_soft = task.make_evaluator()->evaluate(soft);
  ASSERT_TRUE(all_soft.valid);
  EXPECT_GT(run.final_evaluation.measurements[0], 1.3 * all_soft.measurements[0]);
}

TEST(GradientDesign, MovesModesOutOfAnAvoidedBand) {
  ResonanceSetup s = reachable_setup(5);
  // A band around the second target: matching it exactly is now penalised, so the result
  // gives up some error to leave the band.
  s.bands = {{s.targets_hz[1] * 0.97, s.targets_hz[1] * 1.03}};
  const ResonanceTask task(s);
  core::EvaluationPool pool(task, 2);
  const GradientSummary run = GradientDesign(task, pool, quick_options()).run();
  ASSERT_NE(run.termination, Termination::kFailed) << run.message;
  EXPECT_TRUE(task.objective().modes_in_bands(run.final_evaluation.measurements).empty())
      << "mode 2 at " << run.final_evaluation.measurements[1] << " Hz";
}

TEST(GradientDesign, LeastSquaresWithCeresAndAnInitialDesignThatIsNeverWorsened) {
  const ResonanceTask task(reachable_setup(5));
  core::EvaluationPool pool(task, 2);
  GradientOptions o = quick_options();
  o.algorithm = Algorithm::kLeastSquares;
  const GradientSummary lsq = GradientDesign(task, pool, o).run();
  ASSERT_NE(lsq.termination, Termination::kFailed) << lsq.message;
  EXPECT_EQ(lsq.algorithm, "lsq");
  const double start_loss = task.make_continuous_evaluator({1.0})->evaluate(std::vector<double>(36, 0.5), false).loss;
  EXPECT_LT(lsq.final_loss, 0.1 * start_loss);
  // A good discrete initial design (the hybrid method's) is kept or improved.
  const GradientSummary hybrid = GradientDesign(task, pool, quick_options(90), lsq.final_design).run();
  EXPECT_LE(hybrid.final_loss, lsq.final_loss);
}

// The printable layout is a point of the relaxation, so the continuous optimum reported is never
// above it. Here the continuous loss cannot reach the discrete one: the targets are the stiff
// square-section beam's own frequencies, whose first bending pair is repeated, and the smoothed
// pair of the continuous loss stays delta / 2 apart near a crossing, so every continuous design
// is above the exact layout's loss (about 0). Started from that layout, the run keeps it, and
// the optimum reported is the layout itself, with nothing lost to printability.
TEST(GradientDesign, TheContinuousOptimumIsNeverAboveThePrintableLayout) {
  ResonanceSetup s = beam_setup({8, 2, 2}, MaterialLibrary::builtin("paper-two"), 4);
  const std::vector<double> stiff(32, 1.0);
  {
    const ResonanceTask probe(s);
    const core::Evaluation e = probe.make_evaluator()->evaluate(probe.phenotype(stiff));
    ASSERT_TRUE(e.valid);
    ASSERT_NEAR(e.measurements[0], e.measurements[1], 1e-6 * e.measurements[0]);  // the repeated pair
    s.targets_hz = e.measurements;
  }
  const ResonanceTask task(s);
  const double relaxed_at_layout = task.make_continuous_evaluator({1.0})->evaluate(stiff, false).loss;
  core::EvaluationPool pool(task, 2);
  const GradientSummary run = GradientDesign(task, pool, quick_options(120), stiff).run();
  ASSERT_NE(run.termination, Termination::kFailed) << run.message;
  EXPECT_LT(run.final_loss, 1e-3 * relaxed_at_layout);  // the exact layout, kept
  EXPECT_LE(run.best_continuous_loss, run.final_loss) << run.message;
  EXPECT_EQ(run.continuous_design, run.final_design);
  EXPECT_EQ(run.continuous_source, "the printable layout itself, none found lower");
}

// Residuals of a discrete evaluation, the pair polish's model: their squares sum to the loss.
TEST(Relaxation, DiscreteResidualsSumToTheLoss) {
  for (auto weighting : {resonance::ErrorWeighting::kLinear, resonance::ErrorWeighting::kQuadratic,
                         resonance::ErrorWeighting::kUniform}) {
    ResonanceSetup s = reachable_setup(3);
    s.weighting = weighting;
    const ResonanceTask task(s);
    for (unsigned seed : {1u, 2u, 3u}) {
      const core::Evaluation e = task.make_evaluator()->evaluate(test::random_layout({12, 3, 1}, 20 + seed, {2}));
      const std::vector<double> r = task.residuals(e);
      ASSERT_EQ(r.size(), 4u);
      EXPECT_NEAR(dot(r, r), task.loss(e), 1e-12 * task.loss(e)) << core::name_of(weighting) << ", layout " << seed;
    }
  }
  // With bands the loss needs modes an evaluation does not keep: no residuals, no pair model.
  ResonanceSetup banded = reachable_setup(3);
  banded.bands = {{banded.targets_hz[1] * 0.97, banded.targets_hz[1] * 1.03}};
  const ResonanceTask task(banded);
  EXPECT_TRUE(task.residuals(task.make_evaluator()->evaluate(test::random_layout({12, 3, 1}, 21, {2}))).empty());
}

// Targets no two-material layout meets (a random layout's frequencies, moved by a few %), so
// the polish ends where no change helps rather than at zero.
ResonanceSetup unreachable_setup(unsigned seed) {
  ResonanceSetup s = reachable_setup(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.04, 0.04);
  for (double& t : s.targets_hz) t *= 1.0 + u(rng);
  std::sort(s.targets_hz.begin(), s.targets_hz.end());
  return s;
}

// The same run with single changes only and with the pair polish.
struct PolishRuns {
  GradientSummary single, pairs;
};
PolishRuns polish_both(const ResonanceTask& task) {
  core::EvaluationPool pool(task, 2);
  GradientOptions o = quick_options(600);
  o.polish = PolishMoves::kSingle;
  PolishRuns runs{GradientDesign(task, pool, o).run(), {}};
  o.polish = PolishMoves::kPairs;
  runs.pairs = GradientDesign(task, pool, o).run();
  return runs;
}

class PolishSweep : public ::testing::TestWithParam<unsigned> {};

// The pair polish continues the single polish's course with improving moves only, so it is
// never worse, and it ends where no single change improves (every one solved exactly).
TEST_P(PolishSweep, PairsAreNeverWorseAndEndAtASingleChangeOptimum) {
  const ResonanceTask task(unreachable_setup(GetParam()));
  const auto [single, pairs] = polish_both(task);
  ASSERT_NE(pairs.termination, Termination::kFailed) << pairs.message;
  EXPECT_EQ(single.polish_pairs, 0);
  EXPECT_EQ(single.polish_exact_passes, 0);
  EXPECT_GE(pairs.polish_exact_passes, 1);  // 36 voxels: the budget allows it
  EXPECT_EQ(pairs.thresholded_loss, single.thresholded_loss);
  EXPECT_LE(pairs.final_loss, single.final_loss);
  // The printable layout is a point of the relaxation: the continuous optimum reported is never
  // above it, so the loss lost to printability is never negative (not even by rounding).
  for (const GradientSummary* s : {&single, &pairs}) EXPECT_LE(s->best_continuous_loss, s->final_loss) << s->message;
  EXPECT_LE(pairs.solves, 600);
  EXPECT_GE(pairs.polish_changes, 2 * pairs.polish_pairs);
  ASSERT_EQ(pairs.termination, Termination::kConverged) << pairs.message;
  auto exact = task.make_evaluator();
  for (std::size_t v = 0; v < pairs.final_design.size(); ++v) {
    std::vector<double> flipped = pairs.final_design;
    flipped[v] = 1.0 - flipped[v];
    EXPECT_GE(task.loss(exact->evaluate(task.phenotype(flipped))), pairs.final_loss * (1.0 - 1e-12)) << "voxel " << v;
  }
}

INSTANTIATE_TEST_SUITE_P(Profiles, PolishSweep, ::testing::Values(1u, 2u, 3u, 4u, 5u, 6u));

// Where the single polish stops (profile 2 of the sweep), two changes together still help: the
// pairs' model finds them (two pairs, 40 % lower loss when this test was written).
TEST(GradientDesign, PairsImproveWhereNoSingleChangeDoes) {
  const auto [single, pairs] = polish_both(ResonanceTask(unreachable_setup(2)));
  EXPECT_GE(pairs.polish_pairs, 1);
  EXPECT_LT(pairs.final_loss, 0.8 * single.final_loss);
}

// The polish share is taken from the starts: each start gets (budget - polish - refine) / starts
// solves, so a larger share leaves the starts fewer, and the whole run stays within the budget.
TEST(GradientDesign, ThePolishShareComesOutOfTheStarts) {
  const ResonanceTask task(unreachable_setup(1));
  core::EvaluationPool pool(task, 2);
  const auto run = [&](double share) {
    GradientOptions o = quick_options(400);
    o.polish_share = share;
    return GradientDesign(task, pool, o).run();
  };
  const GradientSummary none = run(0.0), half = run(0.5);
  long most_none = 0, most_half = 0;
  for (const StartRecord& r : none.starts) most_none = std::max(most_none, r.solves);
  for (const StartRecord& r : half.starts) most_half = std::max(most_half, r.solves);
  EXPECT_LE(most_none, (400 - 40) / 2);
  EXPECT_LE(most_half, (400 - 200 - 40) / 2);
  EXPECT_GT(most_none, most_half) << most_none << " " << most_half;  // the starts use what they are given
  EXPECT_LE(none.solves, 400);
  EXPECT_LE(half.solves, 400);
}

// A budget is a limit, never a target to overshoot: from the smallest valid budget up, with one
// or several starts and either optimizer, a run uses at most its budget. (Before the minimum
// was refused, the steps' floors of 5 solves made --budget 10 with 4 starts use 124.)
struct BudgetCase {
  int starts;
  Algorithm algorithm;
  long above_minimum;  // solves more than the minimum
};

std::ostream& operator<<(std::ostream& out, const BudgetCase& c) {
  return out << c.starts << "starts_" << core::name_of(c.algorithm) << "_plus" << c.above_minimum;
}

class BudgetSweep : public ::testing::TestWithParam<BudgetCase> {};

TEST_P(BudgetSweep, ARunNeverUsesMoreSolvesThanItsBudget) {
  const ResonanceTask task(reachable_setup(5));
  core::EvaluationPool pool(task, 2);
  GradientOptions o = quick_options();
  o.starts = GetParam().starts;
  o.algorithm = GetParam().algorithm;
  o.budget = o.minimum_budget() + GetParam().above_minimum;
  const GradientSummary s = GradientDesign(task, pool, o).run();
  ASSERT_NE(s.termination, Termination::kFailed) << s.message;
  EXPECT_LE(s.solves, o.budget) << s.message;
  EXPECT_LE(pool.evaluations(), s.solves);  // the exact solves are among those counted
  // One solve fewer than the minimum is refused, naming what the starts need.
  GradientOptions less = o;
  less.budget = o.minimum_budget() - 1;
  std::string error;
  EXPECT_FALSE(less.IsValid(&error));
  EXPECT_NE(error.find("is below the " + std::to_string(o.minimum_budget()) + " that " + std::to_string(o.starts) + " start(s) need"),
            std::string::npos)
      << error;
}

INSTANTIATE_TEST_SUITE_P(
    StartsAndOptimizers, BudgetSweep,
    ::testing::Values(BudgetCase{1, Algorithm::kMma, 0}, BudgetCase{2, Algorithm::kMma, 0}, BudgetCase{4, Algorithm::kMma, 0},
                      BudgetCase{4, Algorithm::kMma, 7}, BudgetCase{3, Algorithm::kCcsaq, 13},
                      BudgetCase{2, Algorithm::kLeastSquares, 0}, BudgetCase{4, Algorithm::kLeastSquares, 31},
                      BudgetCase{2, Algorithm::kMma, 200}),
    [](const auto& info) {
      std::ostringstream name;
      name << info.param;
      return name.str();
    });

TEST(GradientDesign, RefusesBadOptionsAndCheckpoints) {
  const ResonanceTask task(reachable_setup(5));
  core::EvaluationPool pool(task, 1);
  std::string error;
  GradientOptions o;
  o.starts = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("starts"), std::string::npos);
  o = GradientOptions{};
  o.filter_radius = -1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THROW(GradientDesign(task, pool, o), InputError);
  EXPECT_THROW(GradientDesign(task, pool, GradientOptions{}, std::vector<double>(5, 0.5)), InputError);
  ResonanceSetup limited = reachable_setup(5);
  limited.max_stiff_fraction = 0.5;
  const ResonanceTask limited_task(limited);
  GradientOptions lsq;
  lsq.algorithm = Algorithm::kLeastSquares;
  EXPECT_THROW(GradientDesign(limited_task, pool, lsq), InputError);
  GradientDesign design(task, pool, quick_options());
  EXPECT_THROW(design.restore(nlohmann::json{{"kind", "neat"}}, "c.json"), InputError);
  EXPECT_THROW(design.restore(nlohmann::json{{"kind", "gradient"}, {"variables", 7}, {"finished_starts", nlohmann::json::array()}}, "c.json"),
               InputError);
  EXPECT_THROW(design.restore(nlohmann::json{{"kind", "gradient"}, {"variables", 36}, {"finished_starts", {{{"start", 9}}}}}, "c.json"),
               InputError);
}

}  // namespace
}  // namespace evovox::gradient
