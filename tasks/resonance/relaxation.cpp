// The resonance task's continuous relaxation (core::DifferentiableTask): designs, blends,
// constraints and the continuous evaluator with its exact gradient.

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "evovox/fem/modal_model.h"
#include "evovox/resonance/resonance_task.h"

namespace evovox::resonance {
namespace {

// Adjacent eigenvalues closer than this (relative) are smoothed for the continuous loss
// (smooth_close_pairs): each moves by at most half of it, 2.5e-4 in frequency.
constexpr double kPairGap = 1e-3;
// The fitness's residual tolerance (ModalOptions::FrequenciesOnly).
constexpr double kFallbackResidual = 1e-4;

double frequency_of(double eigenvalue) { return std::sqrt(std::max(eigenvalue, 0.0)) / (2.0 * std::numbers::pi); }

class ResonanceContinuousEvaluator : public core::ContinuousEvaluator {
 public:
  ResonanceContinuousEvaluator(const ResonanceTask& task, const fem::ModalOptions& options, double penalty)
      : task_(task), penalty_(penalty), space_(task.design_space()),
        model_(task.setup().envelope, task.setup().library, task.setup().mesh, task.setup().conditions, options) {}

  core::ContinuousEvaluation evaluate(std::span<const double> x, bool derivatives) override {
    core::ContinuousEvaluation e;
    const fem::MaterialBlend blend = task_.blend_of(x, penalty_);
    fem::ModalResult result = model_.solve(blend, last_ ? &*last_ : nullptr);
    e.solves = 1;
    const std::size_t modes = static_cast<std::size_t>(task_.solved_modes());
    // Sensitivities ask for tight shapes (1e-6); a solve that stops short of that but within the
    // fitness's own tolerance still gives frequencies to about 1e-8 and a usable gradient.
    const bool close_enough =
        result.status == fem::ModalStatus::kNotConverged && !result.relative_residuals.empty() &&
        *std::max_element(result.relative_residuals.begin(), result.relative_residuals.end()) <= kFallbackResidual;
    if (!(result.ok() || close_enough) || result.frequencies_hz.size() < modes) {
      e.status = "modal solve: " + std::string(fem::to_string(result.status)) + " (" + result.message + ")";
      return e;
    }
    const FrequencyObjective& objective = task_.objective();
    const std::size_t targets = static_cast<std::size_t>(objective.modes());
    // The modes in the order the objective reads them (shape matching reorders them).
    const std::vector<int> order = task_.mode_order(result);
    for (std::size_t i = 0; i < targets; ++i) {
      const double f = result.frequencies_hz[static_cast<std::size_t>(order[i])], t = objective.targets_hz()[i];
      e.measurements.push_back(f);
      e.objectives.push_back((f - t) / t);
    }
    std::vector<double> eigenvalues(modes);
    for (std::size_t i = 0; i < modes; ++i) eigenvalues[i] = result.eigenvalues[static_cast<std::size_t>(order[i])];
    Eigen::MatrixXd sensitivities;
    if (derivatives) {
      const Eigen::MatrixXd all = model_.eigenvalue_sensitivities(blend, result);
      sensitivities.resize(all.rows(), static_cast<Eigen::Index>(modes));
      for (std::size_t i = 0; i < modes; ++i) sensitivities.col(static_cast<Eigen::Index>(i)) = all.col(order[i]);
    } else {
      sensitivities.resize(0, static_cast<Eigen::Index>(modes));
    }
    // Sorted eigenvalues have kinks where two cross; tracked by shape they do not.
    if (task_.setup().matching == ModeMatching::kSorted) smooth_close_pairs(eigenvalues, sensitivities, kPairGap);
    std::vector<double> frequencies(modes);
    for (std::size_t i = 0; i < modes; ++i) frequencies[i] = frequency_of(eigenvalues[i]);
    e.loss = objective.loss(frequencies);
    e.residuals = objective.residuals(frequencies);
    if (derivatives) {
      const core::DesignSpace& space = space_;
      const double scale = space.levels - 1;  // d fraction / d x
      const Eigen::VectorXd grid_gradient = objective.gradient(frequencies, sensitivities);
      const Eigen::MatrixXd jacobian = objective.residual_gradient_wrt_eigenvalues(frequencies) * sensitivities.transpose();
      const std::size_t n = space.voxels.size();
      e.gradient.resize(n);
      e.jacobian.resize(static_cast<std::size_t>(jacobian.rows()) * n);
      for (std::size_t v = 0; v < n; ++v) {
        const auto g = static_cast<Eigen::Index>(space.voxels[v]);
        e.gradient[v] = scale * grid_gradient[g];
        for (Eigen::Index k = 0; k < jacobian.rows(); ++k) e.jacobian[static_cast<std::size_t>(k) * n + v] = scale * jacobian(k, g);
      }
    }
    last_ = std::move(result);
    e.ok = true;
    e.status = "ok";
    return e;
  }

 private:
  const ResonanceTask& task_;
  double penalty_;
  core::DesignSpace space_;
  fem::ModalModel model_;
  std::optional<fem::ModalResult> last_;  // warm start of the next solve
};

}  // namespace

int ResonanceTask::solved_modes() const {
  const int targets = setup_.modal.mode_count;
  return std::max({targets, setup_.band_modes, setup_.matching == ModeMatching::kShape ? 2 * targets : 0});
}

core::DesignSpace ResonanceTask::design_space() const {
  core::DesignSpace space;
  space.grid = setup_.envelope.size();
  space.voxel_size_m = setup_.envelope.voxel_size_m();
  space.voxels = design_voxels_;
  space.levels = static_cast<int>(order_.size());
  return space;
}

fem::MaterialBlend ResonanceTask::blend_of(std::span<const double> x, double penalty) const {
  assert(x.size() == design_voxels_.size() && "one variable per envelope voxel");
  const MaterialIndex soft = order_.front();
  fem::MaterialBlend blend = fem::MaterialBlend::uniform(setup_.envelope.size(), soft, soft, 0.0, penalty);
  const int segments = static_cast<int>(order_.size()) - 1;
  for (std::size_t v = 0; v < x.size(); ++v) {
    const double s = std::clamp(x[v], 0.0, 1.0) * segments;
    const int k = std::min(static_cast<int>(std::floor(s)), segments - 1);
    const std::size_t g = design_voxels_[v];
    blend.from[g] = order_[static_cast<std::size_t>(k)];
    blend.to[g] = order_[static_cast<std::size_t>(k) + 1];
    blend.fraction[g] = std::clamp(s - k, 0.0, 1.0);
  }
  return blend;
}

VoxelLayout ResonanceTask::phenotype(std::span<const double> x) const {
  assert(x.size() == design_voxels_.size() && "one variable per envelope voxel");
  VoxelLayout layout(setup_.envelope.size(), setup_.envelope.voxel_size_m());
  const double segments = static_cast<double>(order_.size()) - 1.0;
  for (std::size_t v = 0; v < x.size(); ++v) {
    const auto level = static_cast<std::size_t>(std::lround(std::clamp(x[v], 0.0, 1.0) * segments));
    layout.materials()[design_voxels_[v]] = order_[level];
  }
  return layout;
}

std::vector<double> ResonanceTask::design_of(const VoxelLayout& phenotype) const {
  std::vector<double> x(design_voxels_.size(), 0.0);
  const double segments = static_cast<double>(order_.size()) - 1.0;
  for (std::size_t v = 0; v < x.size(); ++v) {
    const MaterialIndex m = phenotype.materials()[design_voxels_[v]];
    const auto it = std::find(order_.begin(), order_.end(), m);
    x[v] = it == order_.end() ? 0.0 : static_cast<double>(it - order_.begin()) / segments;
  }
  return x;
}

double ResonanceTask::loss(const core::Evaluation& evaluation) const {
  if (!evaluation.valid || !(evaluation.fitness > 0.0)) return std::numeric_limits<double>::infinity();
  return 1.0 / evaluation.fitness;
}

std::vector<double> ResonanceTask::residuals(const core::Evaluation& evaluation) const {
  if (!evaluation.valid || !objective().bands().empty()) return {};
  return objective().residuals(evaluation.measurements);
}

std::vector<core::LinearConstraint> ResonanceTask::constraints() const {
  std::vector<core::LinearConstraint> list;
  const std::size_t n = design_voxels_.size();
  if (setup_.max_stiff_fraction) {
    list.push_back({"stiff_fraction", std::vector<double>(n, 1.0 / static_cast<double>(n)), *setup_.max_stiff_fraction});
  }
  if (setup_.max_mass_kg) {
    // Linear in x between two materials: the mass of the all-soft part plus x_v times each
    // voxel's difference (with more materials the blend is piecewise linear; the build of the
    // task refuses that case).
    const double volume = std::pow(setup_.envelope.voxel_size_m(), 3);
    const double soft = setup_.library.at(order_.front()).density_kg_per_m3 * volume;
    const double stiff = setup_.library.at(order_.back()).density_kg_per_m3 * volume;
    list.push_back({"mass_kg", std::vector<double>(n, stiff - soft), *setup_.max_mass_kg - soft * static_cast<double>(n)});
  }
  return list;
}

std::unique_ptr<core::ContinuousEvaluator> ResonanceTask::make_continuous_evaluator(
    const core::RelaxationOptions& relaxation) const {
  // Sensitivities need the mode shapes: tighter than the fitness's FrequenciesOnly tolerances.
  fem::ModalOptions options = setup_.modal;
  options.mode_count = solved_modes();
  options.residual_tolerance = std::min(options.residual_tolerance, 1e-6);
  options.lanczos_tolerance = std::min(options.lanczos_tolerance, 1e-7);
  return std::make_unique<ResonanceContinuousEvaluator>(*this, options, relaxation.penalty);
}

double ResonanceTask::mass_kg(const VoxelLayout& layout) const {
  const double volume = std::pow(layout.voxel_size_m(), 3);
  double mass = 0.0;
  for (const std::size_t g : design_voxels_) mass += setup_.library.at(layout.materials()[g]).density_kg_per_m3 * volume;
  return mass;
}

double ResonanceTask::stiff_fraction(const VoxelLayout& layout) const {
  const std::vector<double> x = design_of(layout);
  double sum = 0.0;
  for (double v : x) sum += v;
  return x.empty() ? 0.0 : sum / static_cast<double>(x.size());
}

}  // namespace evovox::resonance
