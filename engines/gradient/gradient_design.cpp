#include "evovox/gradient/gradient_design.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <random>
#include <stdexcept>
#include <thread>

#include "continuous_step.h"
#include "evovox/core/poll_pause.h"
#include "evovox/gradient/design_filter.h"
#include "evovox/materials/input_error.h"
#include "evovox/materials/json_input.h"

namespace evovox::gradient {
namespace {

// How a start's solves are shared: 60 % for the continuous optimum, the rest evenly over the
// continuation steps, each at least kMinSolvesPerStep.
long first_step_solves(long start_budget) {
  return std::max<long>(kMinSolvesPerStep, static_cast<long>(0.6 * static_cast<double>(start_budget)));
}
long continuation_step_solves(long start_budget, std::size_t steps) {
  if (steps == 0) return 0;
  return std::max<long>(kMinSolvesPerStep, (start_budget - first_step_solves(start_budget)) / static_cast<long>(steps));
}
long share_of(double share, long budget) { return static_cast<long>(share * static_cast<double>(budget)); }
long start_budget_of(const GradientOptions& o, long budget) {
  return (budget - share_of(o.polish_share, budget) - share_of(o.refine_share, budget)) / o.starts;
}

}  // namespace

long GradientOptions::minimum_budget() const {
  constexpr long kLargest = 100000000;
  for (long b = 10; b <= kLargest; ++b) {
    const long per_start = start_budget_of(*this, b);
    const long used = first_step_solves(per_start) + static_cast<long>(betas.size()) * continuation_step_solves(per_start, betas.size());
    // The starts (which may exceed their share by the steps' floors), their thresholds and a
    // hybrid's initial layout within the budget: the polish and the refinement take only what
    // is left.
    if (per_start >= 1 && starts * used + starts + 1 <= b) return b;
  }
  return kLargest + 1;
}

bool GradientOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (starts < 1 || starts > 1000) return fail("starts = " + std::to_string(starts) + " is outside the allowed range 1..1000");
  if (budget < 10 || budget > 100000000) {
    return fail("budget = " + std::to_string(budget) + " modal solves is outside the allowed range 10..100000000");
  }
  // At least a tenth of the budget is left for the starts.
  if (!(refine_share >= 0.0 && refine_share < 0.9)) {
    return fail("refine_share = " + std::to_string(refine_share) + " is outside the allowed range [0, 0.9)");
  }
  if (!(polish_share >= 0.0 && polish_share + refine_share < 0.9)) {
    return fail("polish_share = " + std::to_string(polish_share) + " is outside the allowed range [0, " +
                std::to_string(0.9 - refine_share) + ") (with refine_share " + std::to_string(refine_share) +
                ", the two below 0.9)");
  }
  if (!(filter_radius >= 0.0 && filter_radius <= 20.0)) {
    return fail("filter_radius = " + std::to_string(filter_radius) + " voxels is outside the allowed range 0..20");
  }
  if (!(penalty >= 1.0 && penalty <= 10.0)) return fail("penalty = " + std::to_string(penalty) + " is outside 1..10");
  for (double b : betas) {
    if (!(b > 0.0 && b <= 1000.0)) return fail("every projection sharpness (beta) must be in (0, 1000]");
  }
  if (!(eta > 0.0 && eta < 1.0)) return fail("eta must be in (0, 1)");
  if (!(relative_tolerance > 0.0 && relative_tolerance < 1.0)) return fail("relative_tolerance must be in (0, 1)");
  if (polish_batch < 1 || polish_batch > 10000) return fail("polish_batch must be in 1..10000");
  if (polish_rounds_without_gain < 1) return fail("polish_rounds_without_gain must be >= 1");
  if (const long least = minimum_budget(); budget < least) {
    return fail("budget = " + std::to_string(budget) + " modal solves is below the " + std::to_string(least) + " that " +
                std::to_string(starts) + " start(s) need (each at least " + std::to_string(kMinSolvesPerStep) +
                " solves for its continuous optimum and for each of its " + std::to_string(betas.size()) +
                " projection steps, and one for its threshold); raise the budget or lower the starts");
  }
  return true;
}

std::string_view to_string(Termination termination) {
  switch (termination) {
    case Termination::kConverged: return "converged";
    case Termination::kBudgetExhausted: return "budget_exhausted";
    case Termination::kFailed: return "failed";
  }
  return "unknown";
}

namespace {

nlohmann::json start_json(const StartRecord& r) {
  return {{"start", r.start},
          {"continuous_loss", r.continuous_loss},
          {"continuous_design", r.continuous_design},
          {"continuous_objectives", r.continuous_objectives},
          {"projected_loss", r.projected_loss},
          {"discrete_loss", r.discrete_loss},
          {"discrete_design", r.discrete_design},
          {"solves", r.solves},
          {"status", r.status}};
}

// The level nearest to x of `levels` equally spaced values in [0, 1].
double nearest_level(double x, int levels) {
  const double segments = levels - 1;
  return std::round(std::clamp(x, 0.0, 1.0) * segments) / segments;
}

bool feasible(const std::vector<core::LinearConstraint>& constraints, std::span<const double> x) {
  for (const auto& c : constraints) {
    if (core::exceeds_bound(c.value(x), c.bound)) return false;
  }
  return true;
}

// A single-level change of one variable, with its effect on the task's residuals.
struct Move {
  std::size_t voxel;
  double level;
  std::vector<double> d;
};

// The `limit` most promising feasible pairs of moves at x by the least-squares model
// |r + d_a + d_b|^2: it sees two changes cancel in a mode, which the gradient alone cannot.
std::vector<std::vector<double>> rank_pairs(const std::vector<double>& r, std::vector<Move> moves, const std::vector<double>& x,
                                            const std::vector<core::LinearConstraint>& constraints, std::size_t limit) {
  const std::size_t rows = r.size();
  auto model = [&](const Move& a, const Move* b) {
    double sum = 0.0;
    for (std::size_t k = 0; k < rows; ++k) {
      const double v = r[k] + a.d[k] + (b ? b->d[k] : 0.0);
      sum += v * v;
    }
    return sum;
  };
  // Pairs among the 2 000 best single moves by the same model at most (2 million pairs): a move
  // whose own prediction is far worse is rarely rescued by one partner.
  constexpr std::size_t kPool = 2000;
  if (moves.size() > kPool) {
    std::vector<double> single(moves.size());
    for (std::size_t i = 0; i < moves.size(); ++i) single[i] = model(moves[i], nullptr);
    std::vector<std::size_t> order(moves.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return single[a] < single[b]; });
    std::vector<Move> kept;
    for (std::size_t i = 0; i < kPool; ++i) kept.push_back(std::move(moves[order[i]]));
    moves = std::move(kept);
  }
  if (moves.size() < 2) return {};
  struct Scored {
    double predicted;
    std::size_t a, b;
  };
  std::vector<Scored> scored;
  scored.reserve(moves.size() * (moves.size() - 1) / 2);
  for (std::size_t a = 0; a < moves.size(); ++a) {
    for (std::size_t b = a + 1; b < moves.size(); ++b) {
      if (moves[a].voxel != moves[b].voxel) scored.push_back({model(moves[a], &moves[b]), a, b});
    }
  }
  // Ties broken by the pair's indices, so the order never depends on the sort's implementation.
  auto before = [](const Scored& p, const Scored& q) {
    return p.predicted < q.predicted || (p.predicted == q.predicted && (p.a < q.a || (p.a == q.a && p.b < q.b)));
  };
  std::vector<std::vector<double>> result;
  // Infeasible pairs are skipped, so sort a few times more than needed first.
  for (std::size_t want = std::min(scored.size(), 4 * limit);; want = std::min(scored.size(), 4 * want)) {
    std::partial_sort(scored.begin(), scored.begin() + static_cast<std::ptrdiff_t>(want), scored.end(), before);
    result.clear();
    for (std::size_t i = 0; i < want && result.size() < limit; ++i) {
      std::vector<double> trial = x;
      trial[moves[scored[i].a].voxel] = moves[scored[i].a].level;
      trial[moves[scored[i].b].voxel] = moves[scored[i].b].level;
      if (feasible(constraints, trial)) result.push_back(std::move(trial));
    }
    if (result.size() >= limit || want == scored.size()) return result;
  }
}

}  // namespace

nlohmann::json GradientSummary::to_json() const {
  nlohmann::json starts_json = nlohmann::json::array();
  for (const StartRecord& r : starts) {
    starts_json.push_back({{"start", r.start},
                           {"continuous_loss", r.continuous_loss},
                           {"projected_loss", r.projected_loss},
                           {"discrete_loss", r.discrete_loss},
                           {"solves", r.solves},
                           {"status", r.status}});
  }
  return {{"termination", std::string(gradient::to_string(termination))},
          {"message", message},
          {"algorithm", algorithm},
          {"starts", starts_json},
          {"best_start", best_start},
          {"polished_from", polished_initial ? std::string("the initial design") : "start " + std::to_string(polished_start)},
          {"best_continuous_loss", best_continuous_loss},
          {"continuous_source", continuous_source},
          {"thresholded_loss", thresholded_loss},
          {"final_loss", final_loss},
          {"loss_lost_to_printability", final_loss - best_continuous_loss},
          {"polish_changes", polish_changes},
          {"polish_pairs", polish_pairs},
          {"polish_exact_passes", polish_exact_passes},
          {"solves", solves},
          {"seconds", seconds}};
}

GradientDesign::GradientDesign(const core::DifferentiableTask& task, core::BatchEvaluator& evaluator,
                               GradientOptions options, std::optional<std::vector<double>> initial)
    : task_(task), evaluator_(evaluator), options_(std::move(options)), initial_(std::move(initial)),
      space_(task.design_space()), constraints_(task.constraints()) {
  std::string error;
  if (!options_.IsValid(&error)) throw InputError("gradient options: " + error);
  if (space_.voxels.empty()) throw InputError("gradient design: the task has no design variables");
  if (space_.levels < 2) throw InputError("gradient design: the task's variables have fewer than two levels");
  if (initial_ && initial_->size() != space_.voxels.size()) {
    throw InputError("gradient design: the initial design has " + std::to_string(initial_->size()) +
                     " variables, the task " + std::to_string(space_.voxels.size()));
  }
  if (options_.algorithm == Algorithm::kLeastSquares && !constraints_.empty()) {
    throw InputError("gradient design: least squares (lsq) takes bounds only; use mma, ccsaq or slsqp with constraints (" +
                     constraints_.front().name + ")");
  }
  finished_.resize(static_cast<std::size_t>(options_.starts));
}

std::vector<double> GradientDesign::start_design(int start) const {
  const std::size_t n = space_.voxels.size();
  if (start == 0) return initial_ ? *initial_ : std::vector<double>(n, 0.5);
  // A smooth random design: a random level plus per-voxel noise, which the filter smooths.
  std::mt19937_64 rng(options_.seed * 1000003ULL + static_cast<std::uint64_t>(start));
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53); };
  const double level = uniform(0.3, 0.7);
  std::vector<double> x(n);
  for (double& v : x) v = std::clamp(level + uniform(-0.3, 0.3), 0.0, 1.0);
  return x;
}

StartRecord GradientDesign::run_start(int start, std::vector<double> x, const ProgressCallback& progress,
                                      long budget) const {
  StartRecord record;
  record.start = start;
  const DesignFilter filter(space_, options_.filter_radius);

  // The continuous optimum: per-voxel graded materials (linear rule, no filter, no projection),
  // the relaxation that contains every discrete design; 60 % of the start's solves.
  const DesignFilter identity(space_, 0.0);
  const long first = first_step_solves(budget);
  const long per_step = continuation_step_solves(budget, options_.betas.size());
  auto linear = task_.make_continuous_evaluator({1.0});
  StepProblem problem{space_, identity, constraints_, *linear, Projection{0.0, options_.eta}, progress};
  StepResult step = run_step(options_.algorithm, problem, x, first, options_.relative_tolerance);
  record.solves += step.solves;
  record.status = step.status;
  if (!step.ok) return record;
  record.continuous_loss = step.best_loss;
  record.continuous_design = step.best_physical;
  record.continuous_objectives = step.best_objectives;
  x = step.best_design;

  // Continuation: penalised stiffness and sharper projections.
  auto penalised = task_.make_continuous_evaluator({options_.penalty});
  std::vector<double> physical = step.best_physical;
  double projected_loss = step.best_loss;
  for (double beta : options_.betas) {
    StepProblem p{space_, filter, constraints_, *penalised, Projection{beta, options_.eta}, progress};
    StepResult s = run_step(options_.algorithm, p, x, per_step, options_.relative_tolerance);
    record.solves += s.solves;
    if (!s.ok) {
      record.status = s.status;
      break;
    }
    x = s.best_design;
    physical = s.best_physical;
    projected_loss = s.best_loss;
    record.status = s.status;
  }
  record.projected_loss = projected_loss;

  // Threshold to the levels, then repair any limit the rounding broke: change first the
  // voxels least committed to their level, in the direction that lowers the violated sum.
  record.discrete_design.resize(physical.size());
  for (std::size_t v = 0; v < physical.size(); ++v) record.discrete_design[v] = nearest_level(physical[v], space_.levels);
  const double step_size = 1.0 / (space_.levels - 1);
  for (const core::LinearConstraint& c : constraints_) {
    std::vector<std::size_t> order(physical.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return std::abs(physical[a] - record.discrete_design[a]) > std::abs(physical[b] - record.discrete_design[b]);
    });
    for (std::size_t v : order) {
      if (!core::exceeds_bound(c.value(record.discrete_design), c.bound)) break;  // as feasible() reads it
      const double down = c.coefficients[v] > 0.0 ? -step_size : step_size;
      const double moved = record.discrete_design[v] + down;
      if (moved >= -1e-12 && moved <= 1.0 + 1e-12) record.discrete_design[v] = nearest_level(moved, space_.levels);
    }
  }
  return record;
}

nlohmann::json GradientDesign::checkpoint() const {
  nlohmann::json starts = nlohmann::json::array();
  for (const auto& r : finished_) {
    if (r) starts.push_back(start_json(*r));
  }
  return {{"kind", "gradient"}, {"variables", space_.voxels.size()}, {"finished_starts", starts}};
}

StartRecord GradientDesign::parse_start(const nlohmann::json& s, const std::string& origin, const std::string& at) const {
  auto bad = [&](const std::string& what) { return InputError(origin + ": " + what); };
  const std::size_t n = space_.voxels.size();
  const double kHuge = std::numeric_limits<double>::max();
  // JSON has no infinity: nlohmann writes a non-finite loss as null, so null reads back as +inf.
  const auto loss = [&](const nlohmann::json& v, const std::string& where) {
    return v.is_null() ? std::numeric_limits<double>::infinity() : json_number(v, where, 0.0, kHuge);
  };
  const auto values = [&](const nlohmann::json& list, const std::string& where, double lo, double hi, bool nulls) {
    if (!list.is_array()) throw bad(where + " must be an array of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = origin + ": " + where + "[" + std::to_string(i) + "]";
      out.push_back(nulls && list[i].is_null() ? std::numeric_limits<double>::quiet_NaN() : json_number(list[i], at, lo, hi));
    }
    return out;
  };
  try {
    StartRecord r;
    r.start = json_int(s.at("start"), origin + ": " + at + ".start", 0, options_.starts - 1);
    r.continuous_loss = loss(s.at("continuous_loss"), origin + ": " + at + ".continuous_loss");
    r.continuous_design = values(s.at("continuous_design"), at + ".continuous_design", 0.0, 1.0, false);
    r.continuous_objectives = values(s.at("continuous_objectives"), at + ".continuous_objectives", -kHuge, kHuge, true);
    const std::size_t objectives = task_.description().objectives.size();
    if (!r.continuous_objectives.empty() && r.continuous_objectives.size() != objectives) {
      throw bad(at + ".continuous_objectives: " + std::to_string(r.continuous_objectives.size()) +
                " values but the task has " + std::to_string(objectives) + " objectives (another configuration)");
    }
    r.projected_loss = loss(s.at("projected_loss"), origin + ": " + at + ".projected_loss");
    r.discrete_loss = loss(s.at("discrete_loss"), origin + ": " + at + ".discrete_loss");
    r.discrete_design = values(s.at("discrete_design"), at + ".discrete_design", 0.0, 1.0, false);
    r.solves = static_cast<long>(json_integer(s.at("solves"), origin + ": " + at + ".solves", 0, std::numeric_limits<long>::max()));
    r.status = s.at("status").get<std::string>();
    const bool failed = r.discrete_design.empty();
    // A start that failed before its continuous optimum keeps neither design; one that got there
    // always has a threshold of it.
    if (failed != r.continuous_design.empty()) {
      throw bad(at + ": start " + std::to_string(r.start) + " has a " + (failed ? "continuous" : "discrete") +
                " design without a " + (failed ? "discrete" : "continuous") +
                " one (a start either failed before its continuous optimum, both empty, or has both)");
    }
    if (!failed && (r.continuous_design.size() != n || r.discrete_design.size() != n)) {
      throw bad(at + ": start " + std::to_string(r.start) + " has designs of " + std::to_string(r.discrete_design.size()) +
                " values but the run has " + std::to_string(n) + " design voxels");
    }
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw bad(at + ": " + describe_json_error(e));
  }
}

void GradientDesign::restore(const nlohmann::json& doc, const std::string& origin) {
  auto bad = [&](const std::string& what) { return InputError(origin + ": " + what); };
  if (!doc.is_object() || doc.value("kind", "") != "gradient") throw bad("not a gradient-design checkpoint (kind)");
  if (!doc.contains("variables") || !doc["variables"].is_number_integer() ||
      doc["variables"].get<std::int64_t>() != static_cast<std::int64_t>(space_.voxels.size())) {
    throw bad("variables does not match the run's design (" + std::to_string(space_.voxels.size()) + ")");
  }
  if (!doc.contains("finished_starts") || !doc["finished_starts"].is_array()) throw bad("finished_starts must be a list");
  const auto& starts = doc["finished_starts"];
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const auto& s = starts[k];
    const std::string at = "finished_starts[" + std::to_string(k) + "]";
    StartRecord r = parse_start(s, origin, at);
    if (finished_[static_cast<std::size_t>(r.start)]) throw bad(at + ": start " + std::to_string(r.start) + " appears twice");
    finished_[static_cast<std::size_t>(r.start)] = std::move(r);
  }
}

long GradientDesign::start_budget() const { return start_budget_of(options_, options_.budget); }

// The wire format of a remote start: the request names the start and carries its design and
// solves (so a worker needs neither the hybrid's NEAT result nor its remaining budget); the reply
// is the start's record as a checkpoint holds it.
std::string GradientDesign::serve_start(const std::string& request) const {
  const nlohmann::json doc = nlohmann::json::parse(request);
  const int start = doc.at("start").get<int>();
  const long budget = doc.at("budget").get<long>();
  std::vector<double> x = doc.at("design").get<std::vector<double>>();
  if (start < 0 || start >= options_.starts || x.size() != space_.voxels.size() || budget < 1) {
    throw std::logic_error("gradient design: a remote start request that does not fit this run");
  }
  return start_json(run_start(start, std::move(x), {}, budget)).dump();
}

void GradientDesign::run_pending_starts(const std::vector<int>& pending, const ProgressCallback& counted,
                                        const std::function<void(StartRecord&&)>& finish) {
  const long budget = start_budget();
  if (remote_ == nullptr || remote_->count() == 0) {
    evaluator_.parallel_for(pending.size(),
                            [&](std::size_t k) { finish(run_start(pending[k], start_design(pending[k]), counted, budget)); });
    return;
  }
  // One queue for this process's threads and the remote slots: whoever is free takes the next
  // start. A feeder thread serves the remote slots, polling with a PollPause (a start takes
  // seconds; the local threads keep the cores).
  std::atomic<std::size_t> next{0};
  std::exception_ptr remote_error;
  std::thread feeder([&]() {
    try {
      int outstanding = 0;
      core::PollPause pause;
      for (;;) {
        while (remote_->idle() > 0) {
          const std::size_t k = next++;
          if (k >= pending.size()) break;
          const nlohmann::json request{{"start", pending[k]}, {"design", start_design(pending[k])}, {"budget", budget}};
          remote_->start(pending[k], request.dump());
          ++outstanding;
        }
        int start = 0;
        std::string reply;
        bool any = false;
        while (remote_->poll(&start, &reply)) {
          StartRecord record = parse_start(nlohmann::json::parse(reply), "a remote start's reply", "start");
          if (record.start != start) throw std::logic_error("gradient design: a remote reply for another start");
          // The remote start's solves count once it is back (the progress display only).
          for (long s = 0; s < record.solves; ++s) counted(0, record.continuous_loss);
          finish(std::move(record));
          --outstanding;
          any = true;
        }
        if (outstanding == 0 && next.load() >= pending.size()) return;
        pause.after(any);
      }
    } catch (...) {
      remote_error = std::current_exception();
    }
  });
  evaluator_.parallel_for(static_cast<std::size_t>(std::max(1, evaluator_.workers())), [&](std::size_t) {
    for (std::size_t k = next++; k < pending.size(); k = next++) {
      finish(run_start(pending[k], start_design(pending[k]), counted, budget));
    }
  });
  feeder.join();
  if (remote_error) std::rethrow_exception(remote_error);
}

GradientSummary GradientDesign::run(const ProgressCallback& progress, const CheckpointCallback& checkpoint_callback) {
  const auto began = std::chrono::steady_clock::now();
  GradientSummary summary;
  summary.algorithm = std::string(core::name_of(options_.algorithm));
  const long refine_budget = static_cast<long>(options_.refine_share * static_cast<double>(options_.budget));
  const long polish_limit = options_.budget - refine_budget;

  // Solves across threads for the progress display only; results never read it.
  std::atomic<long> shown_solves{0};
  std::mutex lock;
  double best_shown = std::numeric_limits<double>::infinity();
  for (const auto& r : finished_) {
    if (r) shown_solves += r->solves;
  }
  ProgressCallback counted = [&](long, double loss) {
    const long solves = ++shown_solves;
    std::lock_guard<std::mutex> guard(lock);
    best_shown = std::min(best_shown, loss);
    if (progress) progress(solves, best_shown);
  };

  std::vector<int> pending;
  for (int s = 0; s < options_.starts; ++s) {
    if (!finished_[static_cast<std::size_t>(s)]) pending.push_back(s);
  }
  run_pending_starts(pending, counted, [&](StartRecord&& record) {
    std::lock_guard<std::mutex> guard(lock);
    finished_[static_cast<std::size_t>(record.start)] = std::move(record);
    if (checkpoint_callback) checkpoint_callback(checkpoint());
  });

  long solves = 0;
  for (const auto& r : finished_) solves += r->solves;
  // Each start's threshold, exactly evaluated (the batch evaluator's cache keeps repeats free).
  const long evaluations_before = evaluator_.evaluations();
  std::vector<int> usable;
  std::vector<VoxelLayout> phenotypes;
  for (const auto& r : finished_) {
    if (!r->discrete_design.empty()) {
      usable.push_back(r->start);
      phenotypes.push_back(task_.phenotype(r->discrete_design));
    }
  }
  const std::vector<core::Evaluation> thresholds = evaluator_.evaluate(phenotypes);
  solves += evaluator_.evaluations() - evaluations_before;
  for (std::size_t k = 0; k < usable.size(); ++k) {
    finished_[static_cast<std::size_t>(usable[k])]->discrete_loss = task_.loss(thresholds[k]);
  }
  for (const auto& r : finished_) summary.starts.push_back(*r);

  // The best continuous optimum, and the best threshold to polish.
  std::optional<std::size_t> best_polish;
  for (std::size_t k = 0; k < usable.size(); ++k) {
    const StartRecord& r = *finished_[static_cast<std::size_t>(usable[k])];
    if (summary.best_start < 0 || r.continuous_loss < summary.starts[static_cast<std::size_t>(summary.best_start)].continuous_loss) {
      summary.best_start = r.start;
    }
    if (!thresholds[k].valid) continue;
    if (!best_polish || r.discrete_loss < task_.loss(thresholds[*best_polish])) best_polish = k;
  }
  // An initial design on the levels (the hybrid method's evolved layout) competes too, so the
  // result is never worse than where the method started.
  std::optional<core::Evaluation> initial_evaluation;
  if (initial_ && std::all_of(initial_->begin(), initial_->end(),
                              [&](double v) { return std::abs(v - nearest_level(v, space_.levels)) < 1e-12; })) {
    const long before = evaluator_.evaluations();
    initial_evaluation = evaluator_.evaluate({task_.phenotype(*initial_)}).front();
    solves += evaluator_.evaluations() - before;
  }
  const bool initial_wins = initial_evaluation && initial_evaluation->valid &&
                            (!best_polish || task_.loss(*initial_evaluation) <= task_.loss(thresholds[*best_polish]));
  if (!best_polish && !initial_wins) {
    summary.termination = Termination::kFailed;
    summary.message = usable.empty() ? "no start produced a design: " + finished_.front()->status
                                     : "no start's design was valid: " + thresholds.front().status;
    summary.solves = solves;
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    return summary;
  }
  summary.best_continuous_loss = std::numeric_limits<double>::infinity();
  if (summary.best_start >= 0) {
    const StartRecord& best = summary.starts[static_cast<std::size_t>(summary.best_start)];
    summary.best_continuous_loss = best.continuous_loss;
    summary.continuous_design = best.continuous_design;
    summary.continuous_objectives = best.continuous_objectives;
    summary.continuous_source = "start " + std::to_string(best.start);
  }
  std::vector<double> x;
  core::Evaluation current;
  if (initial_wins) {
    summary.polished_initial = true;
    x = *initial_;
    current = *initial_evaluation;
  } else {
    summary.polished_start = usable[*best_polish];
    x = finished_[static_cast<std::size_t>(summary.polished_start)]->discrete_design;
    current = thresholds[*best_polish];
  }
  double current_loss = task_.loss(current);
  summary.thresholded_loss = current_loss;

  // The discrete polish: single-voxel changes, best predicted first (linear-rule gradient at the
  // discrete design: its first-order change is that of the whole step), exact re-solves.
  bool budget_hit = false;
  auto linear = task_.make_continuous_evaluator({1.0});
  const double step_size = 1.0 / (space_.levels - 1);
  const std::size_t n = x.size();
  auto solve = [&](const std::vector<std::vector<double>>& designs) {
    std::vector<VoxelLayout> trials;
    for (const auto& d : designs) trials.push_back(task_.phenotype(d));
    const long before = evaluator_.evaluations();
    std::vector<core::Evaluation> results = evaluator_.evaluate(trials);
    solves += evaluator_.evaluations() - before;
    return results;
  };
  auto best_improving = [&](const std::vector<core::Evaluation>& results) {
    std::optional<std::size_t> best;
    for (std::size_t k = 0; k < results.size(); ++k) {
      const double l = task_.loss(results[k]);
      if (l < current_loss * (1.0 - 1e-12) && (!best || l < task_.loss(results[*best]))) best = k;
    }
    return best;
  };
  auto take = [&](std::vector<double> design, const core::Evaluation& evaluation) {
    x = std::move(design);
    current = evaluation;
    current_loss = task_.loss(current);
  };
  // Candidates design_at(0 .. count - 1), best first, solved polish_batch at a time; the best
  // improving one of the first batch that has one is taken. Gives up after
  // polish_rounds_without_gain batches, or at the budget.
  auto improve_in_batches = [&](std::size_t count, const std::function<std::vector<double>(std::size_t)>& design_at) {
    for (std::size_t offset = 0, rounds = 0;
         offset < count && rounds < static_cast<std::size_t>(options_.polish_rounds_without_gain); ++rounds) {
      const long left = polish_limit - solves;
      if (left <= 0) {
        budget_hit = true;
        return false;
      }
      const std::size_t batch =
          std::min({static_cast<std::size_t>(options_.polish_batch), count - offset, static_cast<std::size_t>(left)});
      std::vector<std::vector<double>> designs;
      for (std::size_t k = 0; k < batch; ++k) designs.push_back(design_at(offset + k));
      const std::vector<core::Evaluation> results = solve(designs);
      offset += batch;
      if (const auto best = best_improving(results)) {
        take(std::move(designs[*best]), results[*best]);
        return true;
      }
    }
    return false;
  };
  while (true) {
    if (solves >= polish_limit) {
      budget_hit = true;
      break;
    }
    const core::ContinuousEvaluation at = linear->evaluate(x, true);
    solves += at.solves;
    if (!at.ok) break;
    // Every single-level change within the limits, in voxel order.
    struct Change {
      std::size_t voxel;
      double level;
      double predicted;  // the gradient's first-order change of the loss
    };
    std::vector<Change> changes;
    for (std::size_t v = 0; v < n; ++v) {
      for (double step : {step_size, -step_size}) {
        const double moved = x[v] + step;
        if (moved < -1e-12 || moved > 1.0 + 1e-12) continue;
        std::vector<double> trial = x;
        trial[v] = nearest_level(moved, space_.levels);
        // Beyond a limit: skipped, as half of a pair too (a task may not evaluate it).
        if (!feasible(constraints_, trial)) continue;
        changes.push_back({v, trial[v], at.gradient[v] * step});
      }
    }
    auto changed = [&](const Change& c) {
      std::vector<double> trial = x;
      trial[c.voxel] = c.level;
      return trial;
    };
    std::vector<std::size_t> ranked(changes.size());
    std::iota(ranked.begin(), ranked.end(), 0);
    std::stable_sort(ranked.begin(), ranked.end(),
                     [&](std::size_t a, std::size_t b) { return changes[a].predicted < changes[b].predicted; });
    if (improve_in_batches(ranked.size(), [&](std::size_t k) { return changed(changes[ranked[k]]); })) {
      ++summary.polish_changes;
      continue;
    }
    // At a single-change optimum, two changes together: one that overshoots a mode paired with
    // one that brings it back. When the budget allows a solve per single change (which also
    // finds any the gradient ranked too low), each change's exact effect on the task's
    // residuals gives the pairs' model |r + d_a + d_b|^2; exact re-solves decide. (The gradient's
    // linear model of a whole change is too coarse for this: tried, it found no pair.)
    if (budget_hit || options_.polish != PolishMoves::kPairs) break;
    const std::vector<double> r = task_.residuals(current);
    if (r.empty()) break;
    std::vector<Move> moves;
    std::vector<std::vector<double>> singles;
    for (const Change& c : changes) {
      moves.push_back({c.voxel, c.level, {}});
      singles.push_back(changed(c));
    }
    const long pair_rounds = static_cast<long>(options_.polish_batch) * options_.polish_rounds_without_gain;
    if (polish_limit - solves < static_cast<long>(moves.size()) + pair_rounds) break;
    const std::vector<core::Evaluation> results = solve(singles);
    ++summary.polish_exact_passes;
    if (const auto best = best_improving(results)) {
      take(std::move(singles[*best]), results[*best]);
      ++summary.polish_changes;
      continue;
    }
    std::vector<Move> usable;
    for (std::size_t k = 0; k < moves.size(); ++k) {
      const std::vector<double> rk = task_.residuals(results[k]);
      if (rk.size() != r.size()) continue;  // invalid
      moves[k].d.resize(r.size());
      for (std::size_t i = 0; i < r.size(); ++i) moves[k].d[i] = rk[i] - r[i];
      usable.push_back(std::move(moves[k]));
    }
    const std::vector<std::vector<double>> pairs =
        rank_pairs(r, std::move(usable), x, constraints_, static_cast<std::size_t>(pair_rounds));
    if (!improve_in_batches(pairs.size(), [&](std::size_t k) { return pairs[k]; })) break;
    summary.polish_changes += 2;
    ++summary.polish_pairs;
  }

  summary.final_design = x;
  summary.final_evaluation = current;
  summary.final_loss = current_loss;

  // A last continuous step from the printable layout: the continuous optimum it is compared
  // with then starts where it ends.
  if (const long left = options_.budget - solves; left >= 5) {
    const DesignFilter identity(space_, 0.0);
    auto refine = task_.make_continuous_evaluator({1.0});
    const StepProblem problem{space_, identity, constraints_, *refine, Projection{0.0, options_.eta}, counted};
    const StepResult step = run_step(options_.algorithm, problem, x, left, options_.relative_tolerance);
    solves += step.solves;
    if (step.ok && step.best_loss < summary.best_continuous_loss) {
      summary.best_continuous_loss = step.best_loss;
      summary.continuous_design = step.best_physical;
      summary.continuous_objectives = step.best_objectives;
      summary.continuous_source = "refined from the printable layout";
    }
  }
  // The printable layout is itself a point of the relaxation. When no continuous design found
  // is below its exact loss (a refinement that finds nothing lower ends at it, where the blend
  // solve's loss differs from the discrete one by rounding, or by a close pair's smoothing), it
  // is the best continuous design known, and the loss lost to printability is zero, not below.
  if (!(summary.best_continuous_loss < summary.final_loss)) {
    summary.best_continuous_loss = summary.final_loss;
    summary.continuous_design = x;
    summary.continuous_objectives = current.objectives;
    summary.continuous_source = "the printable layout itself, none found lower";
  }
  summary.solves = solves;
  // How the design itself ended: the polish converged, or the budget cut it short (the last
  // continuous step always takes what is left and does not count).
  summary.termination = budget_hit ? Termination::kBudgetExhausted : Termination::kConverged;
  char text[256];
  std::snprintf(text, sizeof text,
                "%s: best continuous loss %.6g (%s), threshold %.6g, after %d polish change(s) %.6g; %ld solves",
                std::string(gradient::to_string(summary.termination)).c_str(), summary.best_continuous_loss,
                summary.continuous_source.c_str(), summary.thresholded_loss, summary.polish_changes, summary.final_loss, solves);
  summary.message = text;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return summary;
}

}  // namespace evovox::gradient
