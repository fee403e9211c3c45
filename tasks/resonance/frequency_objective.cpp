#include "evovox/resonance/frequency_objective.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>
#include <string>

#include "evovox/materials/input_error.h"

namespace evovox::resonance {

FrequencyObjective::FrequencyObjective(std::vector<double> targets_hz, std::vector<double> weights)
    : targets_hz_(std::move(targets_hz)), weights_(std::move(weights)) {
  if (weights_.size() != targets_hz_.size()) {
    throw InputError("objective: " + std::to_string(weights_.size()) + " weights for " +
                     std::to_string(targets_hz_.size()) + " targets");
  }
  for (std::size_t i = 0; i < targets_hz_.size(); ++i) {
    if (!(targets_hz_[i] > 0.0) || !std::isfinite(targets_hz_[i])) {
      throw InputError("objective: target " + std::to_string(i + 1) + " must be a positive frequency (Hz)");
    }
    if (!(weights_[i] >= 0.0) || !std::isfinite(weights_[i])) {
      throw InputError("objective: weight " + std::to_string(i + 1) + " must be >= 0");
    }
  }
}

std::vector<double> FrequencyObjective::relative_errors(const std::vector<double>& frequencies_hz) const {
  assert(frequencies_hz.size() >= targets_hz_.size() && "a frequency for every target");
  std::vector<double> errors(targets_hz_.size());
  for (std::size_t i = 0; i < targets_hz_.size(); ++i) errors[i] = (frequencies_hz[i] - targets_hz_[i]) / targets_hz_[i];
  return errors;
}

double weighted_squared_error(const std::vector<double>& relative_errors, const std::vector<double>& weights) {
  double sum = 0.0;
  for (std::size_t i = 0; i < relative_errors.size() && i < weights.size(); ++i) {
    sum += weights[i] * relative_errors[i] * relative_errors[i];
  }
  return sum;
}

double resonance_fitness(const std::vector<double>& relative_errors, const std::vector<double>& weights) {
  return 1.0 / std::max(weighted_squared_error(relative_errors, weights), 1e-30);
}

double FrequencyObjective::weighted_squared_error(const std::vector<double>& relative_errors) const {
  return resonance::weighted_squared_error(relative_errors, weights_);
}

double FrequencyObjective::fitness(const std::vector<double>& relative_errors) const {
  return resonance_fitness(relative_errors, weights_);
}

std::vector<double> FrequencyObjective::gradient_wrt_eigenvalues(const std::vector<double>& frequencies_hz) const {
  const std::vector<double> errors = relative_errors(frequencies_hz);
  std::vector<double> g(targets_hz_.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double df_dlambda = 1.0 / (8.0 * std::numbers::pi * std::numbers::pi * frequencies_hz[i]);
    g[i] = 2.0 * weights_[i] * errors[i] / targets_hz_[i] * df_dlambda;
  }
  return g;
}

Eigen::VectorXd FrequencyObjective::gradient(const std::vector<double>& frequencies_hz,
                                             const Eigen::MatrixXd& eigenvalue_sensitivities) const {
  assert(eigenvalue_sensitivities.cols() >= modes() && "a sensitivity column for every target");
  const std::vector<double> g = gradient_wrt_eigenvalues(frequencies_hz);
  Eigen::VectorXd result = Eigen::VectorXd::Zero(eigenvalue_sensitivities.rows());
  for (int i = 0; i < modes(); ++i) result += g[static_cast<std::size_t>(i)] * eigenvalue_sensitivities.col(i);
  return result;
}

}  // namespace evovox::resonance
