#include "evovox/resonance/modal_fit.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <ceres/ceres.h>

#include "ceres_logging.h"
#include "evovox/materials/input_error.h"
#include "text_fields.h"

namespace evovox::resonance {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr std::complex<double> kI{0.0, 1.0};
// Damping ratios the fit may take: a little above zero (an undamped mode's term is infinite at
// its frequency) up to critical.
constexpr double kMinDampingRatio = 1e-9;
constexpr double kMaxDampingRatio = 1.0;
// The dense Jacobian holds 2 x points x parameters doubles; beyond this (400 MB) the fit is
// refused rather than left to exhaust memory.
constexpr double kMaxJacobianEntries = 5e7;
// One iteration's QR of that Jacobian costs about 2 x points x parameters^2 operations; beyond
// this (about a second an iteration) the fit is refused up front rather than left to run for hours.
constexpr double kMaxOperationsPerIteration = 1e9;
// Rounds of dropping weak peaks and fitting the rest again; the last round drops without a refit
// (a dropped mode explained under a tenth of the response at its own peak).
constexpr int kMaxFitRounds = 3;

using detail::format_number;

// The denominator of a mode's term at omega (rad/s): omega_r^2 - omega^2 + 2 i zeta omega_r omega.
std::complex<double> mode_denominator(double omega_r, double zeta, double omega) {
  return {omega_r * omega_r - omega * omega, 2.0 * zeta * omega_r * omega};
}

// A mode's term A_r / denominator at omega (rad/s), receptance (m/N).
std::complex<double> mode_term(const IdentifiedMode& m, double omega) {
  return m.modal_constant / mode_denominator(kTwoPi * m.frequency_hz, m.damping_ratio, omega);
}

// The two Jacobian rows (real, imaginary part) of one point for a block of four parameters.
void write_rows(double* rows, const std::complex<double> (&columns)[4]) {
  for (int c = 0; c < 4; ++c) {
    rows[c] = columns[c].real();
    rows[4 + c] = columns[c].imag();
  }
}

std::complex<double> i_omega_power(double omega, int n) {
  std::complex<double> s = 1.0;
  for (int k = 0; k < n; ++k) s *= kI * omega;
  return s;
}

// One point of the band, as the fit sees it.
struct Point {
  double hz = 0.0;
  double omega = 0.0;                 // rad/s
  std::complex<double> measured;      // in the quantity's unit
  std::complex<double> to_quantity;   // (i omega)^n: receptance -> quantity
  double weight = 0.0;                // 1 / (the size of the response here; see fit_modes)
  int window = -1;                    // the mode whose window holds it
};

struct Peak {
  std::size_t index = 0;
  double prominence = 0.0;
  std::size_t left_stop = 0, right_stop = 0;  // where the scan for a higher point stopped
};

// Local maxima of |measured| that stand out by `min_prominence` (see ModalFitOptions).
std::vector<Peak> find_peaks(const std::vector<Point>& points, double min_prominence) {
  std::vector<double> m(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) m[k] = std::abs(points[k].measured);
  std::vector<Peak> peaks;
  for (std::size_t k = 1; k + 1 < m.size(); ++k) {
    if (!(m[k] > m[k - 1] && m[k] >= m[k + 1])) continue;
    Peak p;
    p.index = k;
    double left_min = m[k], right_min = m[k];
    std::size_t j = k;
    while (j > 0 && m[j - 1] <= m[k]) left_min = std::min(left_min, m[--j]);
    p.left_stop = j;
    j = k;
    while (j + 1 < m.size() && m[j + 1] <= m[k]) right_min = std::min(right_min, m[++j]);
    p.right_stop = j;
    p.prominence = m[k] / std::max(left_min, right_min);
    if (p.prominence >= min_prominence) peaks.push_back(p);
  }
  return peaks;
}

// Starting values of one mode from its peak: frequency (a parabola through log |measured| at the
// three top points), damping (half-power bandwidth within the peak's own range), modal constant
// (the height: an isolated mode's receptance at resonance is A / (2 i zeta omega_r^2)).
IdentifiedMode starting_mode(const std::vector<Point>& points, const Peak& peak) {
  const std::size_t k = peak.index;
  const double x0 = points[k - 1].hz, x1 = points[k].hz, x2 = points[k + 1].hz;
  const double y0 = std::log(std::abs(points[k - 1].measured)), y1 = std::log(std::abs(points[k].measured)),
               y2 = std::log(std::abs(points[k + 1].measured));
  const double denominator = (x0 - x1) * (x0 - x2) * (x1 - x2);
  const double a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denominator;
  const double b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denominator;
  double top_hz = a < 0.0 ? -b / (2.0 * a) : x1;
  if (!std::isfinite(top_hz)) top_hz = x1;
  top_hz = std::clamp(top_hz, x0, x2);

  const double top = std::abs(points[k].measured);
  const double half_power = top / std::sqrt(2.0);
  const auto crossing = [&](std::size_t from, std::size_t to) {  // interpolated, between points from and to
    const double m0 = std::abs(points[from].measured), m1 = std::abs(points[to].measured);
    const double t = (half_power - m0) / (m1 - m0);
    return points[from].hz + t * (points[to].hz - points[from].hz);
  };
  std::optional<double> low, high;
  for (std::size_t j = k; j > peak.left_stop; --j) {
    if (std::abs(points[j - 1].measured) <= half_power) {
      low = crossing(j - 1, j);
      break;
    }
  }
  for (std::size_t j = k; j < peak.right_stop; ++j) {
    if (std::abs(points[j + 1].measured) <= half_power) {
      high = crossing(j + 1, j);
      break;
    }
  }
  double zeta = 0.0;
  if (low && high) {
    zeta = (*high - *low) / (2.0 * top_hz);
  } else if (low || high) {
    zeta = std::abs((low ? *low : *high) - top_hz) / top_hz;
  } else {
    zeta = 0.5 * (x2 - x0) / (2.0 * top_hz);  // narrower than the grid: a guess at its resolution
  }
  IdentifiedMode mode;
  mode.peak_hz = top_hz;
  mode.prominence = peak.prominence;
  mode.frequency_hz = top_hz;
  mode.damping_ratio = std::clamp(zeta, 1e-5, 0.3);
  const double omega = kTwoPi * top_hz;
  const std::complex<double> receptance = points[k].measured / points[k].to_quantity;
  mode.modal_constant = receptance * (2.0 * kI * mode.damping_ratio * omega * omega);
  return mode;
}

// Which window a frequency falls in: of the windows that hold it, the one whose centre is
// nearest in units of its half-width; none (-1) when no window holds it.
int window_of(const std::vector<IdentifiedMode>& modes, double hz) {
  int best = -1;
  double best_distance = 0.0;
  for (std::size_t r = 0; r < modes.size(); ++r) {
    const IdentifiedMode& m = modes[r];
    if (hz < m.window_low_hz || hz > m.window_high_hz) continue;
    const double half = 0.5 * (m.window_high_hz - m.window_low_hz);
    const double distance = std::abs(hz - 0.5 * (m.window_low_hz + m.window_high_hz)) / half;
    if (best < 0 || distance < best_distance) {
      best = static_cast<int>(r);
      best_distance = distance;
    }
  }
  return best;
}

// Where a point lies in its window: -0.5 at the low end, +0.5 at the high end.
double window_position(const IdentifiedMode& m, double hz) {
  return (hz - 0.5 * (m.window_low_hz + m.window_high_hz)) / (m.window_high_hz - m.window_low_hz);
}

// Ceres' view of the model: one parameter block per mode, (f / f0, zeta, Re A / |A0|, Im A / |A0|),
// then, with background terms, one per window, (b0, b1) / |H0| (real and imaginary parts), each
// scaled by its starting magnitude so that every parameter is of order one and the solver's
// tolerances mean the same for all. Residuals: (model - measured) * weight, real and imaginary
// part of each point.
struct Scales {
  std::vector<double> hz;        // f0 of each mode
  std::vector<double> constant;  // |A0| of each mode
  std::vector<double> height;    // |H0|, the receptance at each peak (m/N)
};

class FrfCost : public ceres::CostFunction {
 public:
  FrfCost(const std::vector<Point>& points, const Scales& scales, const std::vector<IdentifiedMode>& windows, bool background)
      : points_(points), scales_(scales), windows_(windows), background_(background) {
    set_num_residuals(static_cast<int>(2 * points.size()));
    for (std::size_t r = 0; r < scales.hz.size(); ++r) mutable_parameter_block_sizes()->push_back(4);
    if (background) {
      for (std::size_t r = 0; r < scales.hz.size(); ++r) mutable_parameter_block_sizes()->push_back(4);
    }
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::size_t modes = scales_.hz.size();
    if (jacobians) {  // a background block is zero outside its window
      for (std::size_t b = modes; background_ && b < 2 * modes; ++b) {
        if (jacobians[b]) std::fill(jacobians[b], jacobians[b] + 2 * points_.size() * 4, 0.0);
      }
    }
    for (std::size_t p = 0; p < points_.size(); ++p) {
      const Point& point = points_[p];
      const double w = point.omega;
      const std::complex<double> factor = point.to_quantity * point.weight;  // d residual / d H
      std::complex<double> h = 0.0;
      for (std::size_t r = 0; r < modes; ++r) {
        const double* x = parameters[r];
        const double omega_r = kTwoPi * scales_.hz[r] * x[0];
        const double zeta = x[1];
        const std::complex<double> a = scales_.constant[r] * std::complex<double>(x[2], x[3]);
        const std::complex<double> d = mode_denominator(omega_r, zeta, w);
        h += a / d;
        if (jacobians && jacobians[r]) {
          const std::complex<double> dd = -a / (d * d);
          const std::complex<double> columns[4] = {
              dd * (2.0 * omega_r + 2.0 * kI * zeta * w) * (kTwoPi * scales_.hz[r]) * factor,
              dd * (2.0 * kI * omega_r * w) * factor,
              scales_.constant[r] / d * factor,
              kI * scales_.constant[r] / d * factor};
          write_rows(jacobians[r] + 2 * p * 4, columns);
        }
      }
      if (background_) {
        const std::size_t g = static_cast<std::size_t>(point.window);
        const double* x = parameters[modes + g];
        const double u = window_position(windows_[g], point.hz);
        h += scales_.height[g] * (std::complex<double>(x[0], x[1]) + u * std::complex<double>(x[2], x[3]));
        if (jacobians && jacobians[modes + g]) {
          const std::complex<double> columns[4] = {scales_.height[g] * factor, kI * scales_.height[g] * factor,
                                                   u * scales_.height[g] * factor, kI * u * scales_.height[g] * factor};
          write_rows(jacobians[modes + g] + 2 * p * 4, columns);
        }
      }
      const std::complex<double> residual = (point.to_quantity * h - point.measured) * point.weight;
      residuals[2 * p] = residual.real();
      residuals[2 * p + 1] = residual.imag();
      if (!std::isfinite(residual.real()) || !std::isfinite(residual.imag())) return false;
    }
    return true;
  }

 private:
  const std::vector<Point>& points_;
  const Scales& scales_;
  const std::vector<IdentifiedMode>& windows_;
  bool background_;
};

double rms_weighted(const std::vector<Point>& points, const std::vector<IdentifiedMode>& modes, FrfQuantity quantity) {
  double sum = 0.0;
  for (const Point& p : points) sum += std::norm((modal_model_value(modes, quantity, p.hz) - p.measured) * p.weight);
  return std::sqrt(sum / static_cast<double>(points.size()));
}

}  // namespace

bool ModalFitOptions::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (!(low_hz >= 0.0) || std::isinf(low_hz) || !(high_hz > low_hz)) {
    return fail("--band " + format_number(low_hz) + ":" + format_number(high_hz) +
                ": allowed a low frequency >= 0 Hz below the high one (which may be inf)");
  }
  if (mode_count < 0 || mode_count > kMaxFittedModes) {
    return fail("--modes " + std::to_string(mode_count) + ": allowed 0 (every peak) to " + std::to_string(kMaxFittedModes));
  }
  if (!(min_prominence > 1.0) || !std::isfinite(min_prominence)) {
    return fail("--min-prominence " + format_number(min_prominence) + ": allowed a finite ratio above 1 (1.25 is about 2 dB)");
  }
  if (!(window_half_widths >= 1.0 && window_half_widths <= 1000.0)) {
    return fail("--window " + format_number(window_half_widths) + ": allowed 1..1000 half-power half-widths");
  }
  if (max_iterations < 1 || max_iterations > 10000) {
    return fail("--max-iterations " + std::to_string(max_iterations) + ": allowed 1..10000");
  }
  return true;
}

std::complex<double> modal_model_value(const std::vector<IdentifiedMode>& modes, FrfQuantity quantity, double frequency_hz) {
  const double w = kTwoPi * frequency_hz;
  std::complex<double> h = 0.0;
  for (const IdentifiedMode& m : modes) h += mode_term(m, w);
  const int g = window_of(modes, frequency_hz);
  if (g >= 0) {
    const IdentifiedMode& m = modes[static_cast<std::size_t>(g)];
    h += m.background_m_per_n + window_position(m, frequency_hz) * m.background_slope_m_per_n;
  }
  return i_omega_power(w, power_of_i_omega(quantity)) * h;
}

namespace {

// One fit of the modes of `peaks` (steps 3-5 of fit_modes): fills the summary's modes, points,
// residuals, iterations and covariance note; `weak` gets, per peak, whether its mode ended
// explaining less than kMinOwnShare of the response at its own frequency (or at critical
// damping): a hump of the response between anti-resonances, not a resonance. Unless
// `last_round`, a fit with weak and strong modes is to be done again without the weak ones,
// and gets no standard errors.
struct PeakFit {
  ModalFitStatus status = ModalFitStatus::kFailed;
  std::string message;
  std::vector<bool> weak;
};

constexpr double kMinOwnShare = 0.1;
constexpr std::size_t kMinWindowSide = 4;

PeakFit fit_peaks(const std::vector<Point>& band_points, const std::vector<Peak>& peaks, const ModalFitOptions& options,
                  const MeasuredFrf& frf, bool last_round, ModalFitSummary& summary) {
  PeakFit fit;
  const auto finish = [&](ModalFitStatus status, std::string message) {
    fit.status = status;
    fit.message = std::move(message);
    return fit;
  };
  std::vector<IdentifiedMode> start;
  for (const Peak& p : peaks) {
    IdentifiedMode m = starting_mode(band_points, p);
    // The window: `window_half_widths` half-power half-widths either side of the peak, within
    // the band, and at least kMinWindowSide points either side of the top: on a grid coarser
    // than the peak its eight parameters (the mode's and the background's) need the points.
    const std::size_t below = p.index - std::min(p.index, kMinWindowSide);
    const std::size_t above = std::min(band_points.size() - 1, p.index + kMinWindowSide);
    const double half = std::max(options.window_half_widths * m.damping_ratio * m.frequency_hz,
                                 1.0001 * std::max(m.peak_hz - band_points[below].hz, band_points[above].hz - m.peak_hz));
    m.window_low_hz = std::max(summary.low_hz, m.peak_hz - half);
    m.window_high_hz = std::min(summary.high_hz, m.peak_hz + half);
    start.push_back(m);
  }

  // 3. The points that fit the modes: those in a window, each counting by its error relative
  // to the size of the response there, the larger of the measured magnitude and the sum of the
  // magnitudes of the modes' terms at the starting values. Not the measured magnitude alone:
  // at an anti-resonance the modes' terms cancel, the measured value falls to nearly nothing,
  // and its relative error would let the few points there decide the fit.
  std::vector<Point> points;
  for (Point p : band_points) {
    p.window = window_of(start, p.hz);
    if (p.window < 0) continue;
    double size = 0.0;
    for (const IdentifiedMode& m : start) size += std::abs(mode_term(m, p.omega));
    p.weight = 1.0 / std::max(std::abs(p.to_quantity) * size, std::abs(p.measured));
    points.push_back(p);
  }
  summary.points = points.size();
  const std::size_t parameter_count = (options.background_terms ? 8 : 4) * start.size();
  if (2 * points.size() <= parameter_count) {
    return finish(ModalFitStatus::kFailed, std::to_string(points.size()) + " points in the windows of " +
                                               std::to_string(start.size()) + " modes, too few for " +
                                               std::to_string(parameter_count) +
                                               " parameters (a grid too coarse for the peaks: widen --window)");
  }
  const double operations = 2.0 * static_cast<double>(points.size()) * static_cast<double>(parameter_count * parameter_count);
  if (2.0 * static_cast<double>(points.size()) * static_cast<double>(parameter_count) > kMaxJacobianEntries ||
      operations > kMaxOperationsPerIteration) {
    throw InputError(frf.origin + ": " + std::to_string(points.size()) + " points and " + std::to_string(start.size()) +
                     " modes make a Jacobian of " + format_number(2.0 * points.size() * parameter_count) +
                     " numbers and " + format_number(operations) + " operations an iteration (allowed: " +
                     format_number(kMaxJacobianEntries) + " and " + format_number(kMaxOperationsPerIteration) +
                     "; narrow --band or --window, or fit fewer modes with --modes)");
  }
  summary.initial_rms_relative_residual = rms_weighted(points, start, frf.quantity);

  // 4. The fit.
  Scales scales;
  std::vector<std::array<double, 4>> x(start.size()), background(start.size(), {0.0, 0.0, 0.0, 0.0});
  for (std::size_t r = 0; r < start.size(); ++r) {
    scales.hz.push_back(start[r].frequency_hz);
    scales.constant.push_back(std::abs(start[r].modal_constant));
    scales.height.push_back(std::abs(start[r].modal_constant) /
                            (2.0 * start[r].damping_ratio * std::pow(kTwoPi * start[r].frequency_hz, 2)));
    x[r] = {1.0, start[r].damping_ratio, start[r].modal_constant.real() / scales.constant[r],
            start[r].modal_constant.imag() / scales.constant[r]};
  }
  detail::quiet_ceres_logging();
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<double*> blocks;
  for (auto& block : x) blocks.push_back(block.data());
  if (options.background_terms) {
    for (auto& block : background) blocks.push_back(block.data());
  }
  problem.AddResidualBlock(new FrfCost(points, scales, start, options.background_terms), nullptr, blocks);
  for (std::size_t r = 0; r < x.size(); ++r) {
    problem.SetParameterLowerBound(x[r].data(), 0, summary.low_hz / scales.hz[r]);
    problem.SetParameterUpperBound(x[r].data(), 0, summary.high_hz / scales.hz[r]);
    problem.SetParameterLowerBound(x[r].data(), 1, kMinDampingRatio);
    problem.SetParameterUpperBound(x[r].data(), 1, kMaxDampingRatio);
  }
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = 1e-15;
  solver.parameter_tolerance = 1e-14;
  solver.gradient_tolerance = 1e-20;
  solver.num_threads = 1;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver, &problem, &ceres_summary);
  summary.iterations += static_cast<int>(ceres_summary.iterations.size());
  const ModalFitStatus status = ceres_summary.termination_type == ceres::CONVERGENCE      ? ModalFitStatus::kConverged
                                : ceres_summary.termination_type == ceres::NO_CONVERGENCE ? ModalFitStatus::kNotConverged
                                                                                          : ModalFitStatus::kFailed;

  // 5. The estimates; the weak modes; standard errors (Ceres' covariance times the residual
  // variance) only for a fit that is kept, not for one that is done again without its weak modes.
  for (std::size_t r = 0; r < x.size(); ++r) {
    IdentifiedMode m = start[r];
    m.frequency_hz = scales.hz[r] * x[r][0];
    m.damping_ratio = x[r][1];
    m.modal_constant = scales.constant[r] * std::complex<double>(x[r][2], x[r][3]);
    m.background_m_per_n = scales.height[r] * std::complex<double>(background[r][0], background[r][1]);
    m.background_slope_m_per_n = scales.height[r] * std::complex<double>(background[r][2], background[r][3]);
    summary.modes.push_back(m);
  }
  // Modes in peak order here (fit.weak follows it); fit_modes sorts them by frequency.
  for (const IdentifiedMode& m : summary.modes) {
    const double omega_r = kTwoPi * m.frequency_hz;
    const double own = std::abs(mode_term(m, omega_r)) * std::abs(i_omega_power(omega_r, power_of_i_omega(frf.quantity)));
    const double total = std::abs(modal_model_value(summary.modes, frf.quantity, m.frequency_hz));
    fit.weak.push_back(own < kMinOwnShare * total || m.damping_ratio >= 0.999 * kMaxDampingRatio);
  }
  const bool refit = !last_round && std::count(fit.weak.begin(), fit.weak.end(), true) > 0 &&
                     std::count(fit.weak.begin(), fit.weak.end(), false) > 0;
  if (!refit) {
    const std::size_t residual_count = 2 * points.size();
    const double variance = 2.0 * ceres_summary.final_cost / static_cast<double>(residual_count - parameter_count);
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;  // refuse, rather than pseudo-invert, a rank-deficient fit
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (auto& block : x) pairs.emplace_back(block.data(), block.data());
    const bool have_covariance = status != ModalFitStatus::kFailed && covariance.Compute(pairs, &problem);
    summary.covariance_note = have_covariance
                                  ? "Ceres covariance (dense SVD) times the residual variance " + format_number(variance) +
                                        " (" + std::to_string(residual_count - parameter_count) + " degrees of freedom)"
                                  : "the fit's Jacobian is rank deficient (two modes on one peak, or a mode the data do "
                                    "not determine): no standard errors";
    for (std::size_t r = 0; r < x.size() && have_covariance; ++r) {
      double block_covariance[16];
      if (!covariance.GetCovarianceBlock(x[r].data(), x[r].data(), block_covariance)) continue;
      summary.modes[r].frequency_se_hz = scales.hz[r] * std::sqrt(std::max(0.0, variance * block_covariance[0]));
      summary.modes[r].damping_ratio_se = std::sqrt(std::max(0.0, variance * block_covariance[5]));
    }
  }
  summary.rms_relative_residual = rms_weighted(points, summary.modes, frf.quantity);
  return finish(status, ceres_summary.message);
}

}  // namespace

ModalFitSummary fit_modes(const MeasuredFrf& frf, const ModalFitOptions& options) {
  const auto began = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw InputError(error);
  if (frf.frequency_hz.size() != frf.value.size()) throw std::invalid_argument("fit_modes: as many values as frequencies");

  // 1. The points of the band.
  std::vector<Point> band_points;
  const int n = power_of_i_omega(frf.quantity);
  for (std::size_t k = 0; k < frf.frequency_hz.size(); ++k) {
    const double hz = frf.frequency_hz[k];
    if (hz < options.low_hz || hz > options.high_hz || hz <= 0.0 || std::abs(frf.value[k]) == 0.0) continue;
    Point p;
    p.hz = hz;
    p.omega = kTwoPi * hz;
    p.measured = frf.value[k];
    p.to_quantity = i_omega_power(p.omega, n);
    band_points.push_back(p);
  }
  if (band_points.size() < kMinFrfPoints) {
    throw InputError(frf.origin + ": " + std::to_string(band_points.size()) + " usable points in the band " +
                     format_number(options.low_hz) + "-" + format_number(options.high_hz) +
                     " Hz (above 0 Hz, with a non-zero value; allowed: at least " + std::to_string(kMinFrfPoints) + ")");
  }
  ModalFitSummary summary;
  summary.low_hz = band_points.front().hz;
  summary.high_hz = band_points.back().hz;
  const auto finish = [&](ModalFitStatus status, std::string message) {
    summary.status = status;
    summary.message = std::move(message);
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    return summary;
  };

  // 2. The peaks and the starting values.
  std::vector<Peak> peaks = find_peaks(band_points, options.min_prominence);
  summary.peaks_found = peaks.size();
  const std::string band = format_number(summary.low_hz) + "-" + format_number(summary.high_hz) + " Hz";
  if (peaks.empty() || (options.mode_count > 0 && static_cast<int>(peaks.size()) < options.mode_count)) {
    return finish(ModalFitStatus::kNoPeaks, std::to_string(peaks.size()) + " peaks in " + band + " stand out by a factor " +
                                                format_number(options.min_prominence) +
                                                (options.mode_count > 0 ? ", fewer than the " + std::to_string(options.mode_count) + " asked for" : "") +
                                                " (lower --min-prominence, or widen --band)");
  }
  if (options.mode_count > 0) {
    std::stable_sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.prominence > b.prominence; });
    peaks.resize(static_cast<std::size_t>(options.mode_count));
    std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.index < b.index; });
  } else if (static_cast<int>(peaks.size()) > kMaxFittedModes) {
    return finish(ModalFitStatus::kFailed, std::to_string(peaks.size()) + " peaks in " + band + " stand out by a factor " +
                                               format_number(options.min_prominence) + ", more than the " +
                                               std::to_string(kMaxFittedModes) +
                                               " one fit takes (noise? raise --min-prominence, give --modes, or narrow --band)");
  }
  // A peak whose mode explains little of the response at its own frequency is dropped and the
  // others fitted again, until every mode is a resonance of the data.
  for (int round = 1;; ++round) {
    summary.modes.clear();
    const PeakFit fit = fit_peaks(band_points, peaks, options, frf, round == kMaxFitRounds, summary);
    if (fit.status == ModalFitStatus::kFailed && fit.weak.empty()) return finish(fit.status, fit.message);
    std::vector<Peak> kept;
    for (std::size_t r = 0; r < peaks.size(); ++r) {
      if (r < fit.weak.size() && fit.weak[r]) {
        summary.rejected_peaks_hz.push_back(summary.modes[r].peak_hz);
      } else {
        kept.push_back(peaks[r]);
      }
    }
    if (kept.size() < peaks.size() && !kept.empty() && round < kMaxFitRounds) {
      peaks = std::move(kept);
      continue;
    }
    // The last round keeps its fit of the strong modes and leaves the weak ones out of it.
    std::vector<IdentifiedMode> strong;
    for (std::size_t r = 0; r < summary.modes.size(); ++r) {
      if (!fit.weak[r]) strong.push_back(summary.modes[r]);
    }
    summary.modes = std::move(strong);
    std::sort(summary.modes.begin(), summary.modes.end(),
              [](const IdentifiedMode& a, const IdentifiedMode& b) { return a.frequency_hz < b.frequency_hz; });
    std::sort(summary.rejected_peaks_hz.begin(), summary.rejected_peaks_hz.end());
    if (summary.modes.empty()) {
      return finish(ModalFitStatus::kNoPeaks, "no peak in " + band + " is a resonance: each fitted mode explained less than " +
                                                  format_number(100.0 * kMinOwnShare) + " % of the response at its own frequency");
    }
    return finish(fit.status, fit.message);
  }
}

}  // namespace evovox::resonance
