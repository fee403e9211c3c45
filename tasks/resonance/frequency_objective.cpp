#include "evovox/resonance/frequency_objective.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>

#include "evovox/materials/input_error.h"

namespace evovox::resonance {

namespace {

constexpr double kTwoPiSquaredTimesTwo = 8.0 * std::numbers::pi * std::numbers::pi;  // d lambda / d f = 8 pi^2 f

// The band term's scaled distance sqrt(W) d into the widened band and its derivative by f;
// 0, 0 outside.
std::pair<double, double> band_intrusion(double f, const FrequencyBand& band) {
  const double middle = 0.5 * (band.low_hz + band.high_hz);
  const double low = band.low_hz - kBandMargin * middle, high = band.high_hz + kBandMargin * middle;
  if (!(f > low && f < high)) return {0.0, 0.0};
  const double scale = std::sqrt(kBandWeight) / middle;
  if (f - low <= high - f) return {(f - low) * scale, scale};
  return {(high - f) * scale, -scale};
}

}  // namespace

FrequencyBand parse_band(const std::string& text, const std::string& field) {
  const auto colon = text.find(':');
  FrequencyBand band;
  bool ok = colon != std::string::npos;
  if (ok) {
    char* end = nullptr;
    const std::string low = text.substr(0, colon), high = text.substr(colon + 1);
    band.low_hz = std::strtod(low.c_str(), &end);
    ok = !low.empty() && *end == '\0';
    band.high_hz = std::strtod(high.c_str(), &end);
    ok = ok && !high.empty() && *end == '\0';
  }
  if (!ok || !std::isfinite(band.low_hz) || !std::isfinite(band.high_hz) || !(band.low_hz > 0.0) ||
      !(band.high_hz > band.low_hz)) {
    throw InputError(field + ": '" + text + "' is not a band LOW:HIGH in Hz with 0 < LOW < HIGH");
  }
  return band;
}

FrequencyObjective::FrequencyObjective(std::vector<double> targets_hz, std::vector<double> weights,
                                       std::vector<FrequencyBand> bands)
    : targets_hz_(std::move(targets_hz)), weights_(std::move(weights)), bands_(std::move(bands)) {
  for (std::size_t b = 0; b < bands_.size(); ++b) {
    if (!(bands_[b].low_hz > 0.0) || !(bands_[b].high_hz > bands_[b].low_hz) || !std::isfinite(bands_[b].high_hz)) {
      throw InputError("objective: band " + std::to_string(b + 1) + " must have 0 < low < high (Hz)");
    }
  }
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

double FrequencyObjective::band_penalty(const std::vector<double>& frequencies_hz) const {
  double sum = 0.0;
  for (double f : frequencies_hz) {
    for (const FrequencyBand& band : bands_) {
      const double d = band_intrusion(f, band).first;
      sum += d * d;
    }
  }
  return sum;
}

double FrequencyObjective::loss(const std::vector<double>& frequencies_hz) const {
  const double s = weighted_squared_error(relative_errors(frequencies_hz));
  return bands_.empty() ? s : s + band_penalty(frequencies_hz);
}

std::vector<int> FrequencyObjective::modes_in_bands(const std::vector<double>& frequencies_hz) const {
  std::vector<int> inside;
  for (std::size_t i = 0; i < frequencies_hz.size(); ++i) {
    for (const FrequencyBand& band : bands_) {
      if (band.contains(frequencies_hz[i])) {
        inside.push_back(static_cast<int>(i) + 1);
        break;
      }
    }
  }
  return inside;
}

std::vector<double> FrequencyObjective::gradient_wrt_eigenvalues(const std::vector<double>& frequencies_hz) const {
  const std::vector<double> errors = relative_errors(frequencies_hz);
  std::vector<double> g(frequencies_hz.size(), 0.0);
  for (std::size_t i = 0; i < g.size(); ++i) {
    double dl_df = i < targets_hz_.size() ? 2.0 * weights_[i] * errors[i] / targets_hz_[i] : 0.0;
    for (const FrequencyBand& band : bands_) {
      const auto [d, dd_df] = band_intrusion(frequencies_hz[i], band);
      dl_df += 2.0 * d * dd_df;
    }
    g[i] = dl_df / (kTwoPiSquaredTimesTwo * frequencies_hz[i]);
  }
  return g;
}

Eigen::VectorXd FrequencyObjective::gradient(const std::vector<double>& frequencies_hz,
                                             const Eigen::MatrixXd& eigenvalue_sensitivities) const {
  assert(eigenvalue_sensitivities.cols() >= static_cast<Eigen::Index>(frequencies_hz.size()) &&
         frequencies_hz.size() >= targets_hz_.size() && "a sensitivity column for every frequency");
  const std::vector<double> g = gradient_wrt_eigenvalues(frequencies_hz);
  Eigen::VectorXd result = Eigen::VectorXd::Zero(eigenvalue_sensitivities.rows());
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g[i] != 0.0) result += g[i] * eigenvalue_sensitivities.col(static_cast<Eigen::Index>(i));
  }
  return result;
}

std::vector<double> FrequencyObjective::residuals(const std::vector<double>& frequencies_hz) const {
  const std::vector<double> errors = relative_errors(frequencies_hz);
  std::vector<double> r;
  r.reserve(targets_hz_.size() + frequencies_hz.size() * bands_.size());
  for (std::size_t i = 0; i < errors.size(); ++i) r.push_back(std::sqrt(weights_[i]) * errors[i]);
  for (double f : frequencies_hz) {
    for (const FrequencyBand& band : bands_) r.push_back(band_intrusion(f, band).first);
  }
  return r;
}

Eigen::MatrixXd FrequencyObjective::residual_gradient_wrt_eigenvalues(const std::vector<double>& frequencies_hz) const {
  const std::size_t n = frequencies_hz.size();
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(targets_hz_.size() + n * bands_.size()),
                                            static_cast<Eigen::Index>(n));
  auto df_dlambda = [&](std::size_t i) { return 1.0 / (kTwoPiSquaredTimesTwo * frequencies_hz[i]); };
  for (std::size_t i = 0; i < targets_hz_.size(); ++i) {
    j(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)) = std::sqrt(weights_[i]) / targets_hz_[i] * df_dlambda(i);
  }
  Eigen::Index row = static_cast<Eigen::Index>(targets_hz_.size());
  for (std::size_t i = 0; i < n; ++i) {
    for (const FrequencyBand& band : bands_) {
      j(row++, static_cast<Eigen::Index>(i)) = band_intrusion(frequencies_hz[i], band).second * df_dlambda(i);
    }
  }
  return j;
}

std::vector<int> smooth_close_pairs(std::vector<double>& eigenvalues, Eigen::MatrixXd& sensitivities,
                                    double relative_gap) {
  const bool with_sensitivities = sensitivities.cols() > 0;
  assert((!with_sensitivities || sensitivities.cols() >= static_cast<Eigen::Index>(eigenvalues.size())) &&
         "a column per eigenvalue");
  std::vector<int> smoothed;
  for (std::size_t i = 0; i + 1 < eigenvalues.size(); ++i) {
    const double lo = eigenvalues[i], hi = eigenvalues[i + 1];
    const double mean = 0.5 * (lo + hi), gap = hi - lo;
    const double delta = relative_gap * std::abs(mean);
    if (!(gap < delta)) continue;
    const double g = (gap * gap + delta * delta) / (2.0 * delta);
    eigenvalues[i] = mean - 0.5 * g;
    eigenvalues[i + 1] = mean + 0.5 * g;
    if (with_sensitivities) {
      // d mean and d gap from the pair's columns; g'(d) = d / delta. (delta's own dependence on
      // the mean is kept: d delta = relative_gap d mean.)
      const Eigen::VectorXd d_mean = 0.5 * (sensitivities.col(static_cast<Eigen::Index>(i)) +
                                            sensitivities.col(static_cast<Eigen::Index>(i + 1)));
      const Eigen::VectorXd d_gap = sensitivities.col(static_cast<Eigen::Index>(i + 1)) - sensitivities.col(static_cast<Eigen::Index>(i));
      const double dg_dgap = gap / delta;
      const double dg_ddelta = 0.5 - gap * gap / (2.0 * delta * delta);
      const double sign = mean >= 0.0 ? 1.0 : -1.0;
      const Eigen::VectorXd d_g = dg_dgap * d_gap + dg_ddelta * relative_gap * sign * d_mean;
      sensitivities.col(static_cast<Eigen::Index>(i)) = d_mean - 0.5 * d_g;
      sensitivities.col(static_cast<Eigen::Index>(i + 1)) = d_mean + 0.5 * d_g;
    }
    smoothed.push_back(static_cast<int>(i));
    ++i;  // a pair at a time: the next pair starts after this one
  }
  return smoothed;
}

}  // namespace evovox::resonance
