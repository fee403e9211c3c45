#include "evovox/resonance/modal_fit.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <stdexcept>

#include <Eigen/Dense>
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

// A mode's term A_r / denominator at omega (rad/s) in one response, receptance (m/N).
std::complex<double> mode_term(const IdentifiedMode& m, std::size_t response, double omega) {
  return m.responses[response].modal_constant / mode_denominator(kTwoPi * m.frequency_hz, m.damping_ratio, omega);
}

// Columns `first`.. of the two Jacobian rows (real, imaginary part) of point p in a block
// `width` parameters wide.
template <std::size_t N>
void write_rows(double* block, std::size_t p, std::size_t width, std::size_t first, const std::complex<double> (&columns)[N]) {
  double* real_row = block + 2 * p * width;
  double* imag_row = real_row + width;
  for (std::size_t c = 0; c < N; ++c) {
    real_row[first + c] = columns[c].real();
    imag_row[first + c] = columns[c].imag();
  }
}

std::complex<double> i_omega_power(double omega, int n) {
  std::complex<double> s = 1.0;
  for (int k = 0; k < n; ++k) s *= kI * omega;
  return s;
}

// One point of a response in the band, as the fit sees it.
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

// Local maxima of the magnitudes `m` that stand out by `min_prominence` (see ModalFitOptions).
std::vector<Peak> find_peaks(const std::vector<double>& m, double min_prominence) {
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

// Starting values of one mode from its peak in the magnitudes `m` at frequencies `hz`: frequency
// (a parabola through log m at the three top points), damping (half-power bandwidth within the
// peak's own range), modal constant in each response (the height: an isolated mode's receptance
// at resonance is A / (2 i zeta omega_r^2)).
IdentifiedMode starting_mode(const std::vector<double>& hz, const std::vector<double>& m,
                             const std::vector<std::vector<Point>>& responses, const Peak& peak) {
  const std::size_t k = peak.index;
  const double x0 = hz[k - 1], x1 = hz[k], x2 = hz[k + 1];
  const double y0 = std::log(m[k - 1]), y1 = std::log(m[k]), y2 = std::log(m[k + 1]);
  const double denominator = (x0 - x1) * (x0 - x2) * (x1 - x2);
  const double a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denominator;
  const double b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denominator;
  double top_hz = a < 0.0 ? -b / (2.0 * a) : x1;
  if (!std::isfinite(top_hz)) top_hz = x1;
  top_hz = std::clamp(top_hz, x0, x2);

  const double half_power = m[k] / std::sqrt(2.0);
  const auto crossing = [&](std::size_t from, std::size_t to) {  // interpolated, between points from and to
    const double t = (half_power - m[from]) / (m[to] - m[from]);
    return hz[from] + t * (hz[to] - hz[from]);
  };
  std::optional<double> low, high;
  for (std::size_t j = k; j > peak.left_stop; --j) {
    if (m[j - 1] <= half_power) {
      low = crossing(j - 1, j);
      break;
    }
  }
  for (std::size_t j = k; j < peak.right_stop; ++j) {
    if (m[j + 1] <= half_power) {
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
  for (const std::vector<Point>& points : responses) {
    const std::complex<double> receptance = points[k].measured / points[k].to_quantity;
    ModalResidue start;
    start.modal_constant = receptance * (2.0 * kI * mode.damping_ratio * omega * omega);
    mode.responses.push_back(start);
  }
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

// Ceres' view of the model: one parameter block per mode, (f / f0, zeta), shared by the
// responses, and one per response: (Re A, Im A) / |A0| of every mode, then, with background
// terms, (b0, b1) / |H0| (real and imaginary parts) of every window; each scaled by its starting
// magnitude so that every parameter is of order one and the solver's tolerances mean the same
// for all. One residual block per response: (model - measured) * weight, real and imaginary
// part of each of its points; it touches the modes' blocks and its own alone, so with several
// responses Ceres eliminates the responses' blocks first (Schur complement), each on its own.
struct Scales {
  std::vector<double> hz;                     // f0 of each mode
  std::vector<std::vector<double>> constant;  // |A0| of each mode, per response
  std::vector<std::vector<double>> height;    // |H0|, the receptance at each peak (m/N), per response
};

class FrfCost : public ceres::CostFunction {
 public:
  FrfCost(const std::vector<Point>& points, std::size_t response, const Scales& scales,
          const std::vector<IdentifiedMode>& windows, bool background)
      : points_(points), response_(response), scales_(scales), windows_(windows), background_(background) {
    set_num_residuals(static_cast<int>(2 * points.size()));
    for (std::size_t r = 0; r < scales.hz.size(); ++r) mutable_parameter_block_sizes()->push_back(2);
    mutable_parameter_block_sizes()->push_back(static_cast<int>(response_block_size()));
  }

  std::size_t response_block_size() const { return (background_ ? 6 : 2) * scales_.hz.size(); }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::size_t modes = scales_.hz.size();
    const std::size_t width = response_block_size();
    const double* y = parameters[modes];
    const std::vector<double>& constant = scales_.constant[response_];
    const std::vector<double>& height = scales_.height[response_];
    double* response_jacobian = jacobians ? jacobians[modes] : nullptr;
    // A point's row holds the background columns of its own window alone.
    if (response_jacobian) std::fill(response_jacobian, response_jacobian + 2 * points_.size() * width, 0.0);
    for (std::size_t p = 0; p < points_.size(); ++p) {
      const Point& point = points_[p];
      const double w = point.omega;
      const std::complex<double> factor = point.to_quantity * point.weight;  // d residual / d H
      std::complex<double> h = 0.0;
      for (std::size_t r = 0; r < modes; ++r) {
        const double* x = parameters[r];
        const double omega_r = kTwoPi * scales_.hz[r] * x[0];
        const double zeta = x[1];
        const std::complex<double> a = constant[r] * std::complex<double>(y[2 * r], y[2 * r + 1]);
        const std::complex<double> d = mode_denominator(omega_r, zeta, w);
        h += a / d;
        if (jacobians && jacobians[r]) {
          const std::complex<double> dd = -a / (d * d);
          const std::complex<double> columns[2] = {dd * (2.0 * omega_r + 2.0 * kI * zeta * w) * (kTwoPi * scales_.hz[r]) * factor,
                                                   dd * (2.0 * kI * omega_r * w) * factor};
          write_rows(jacobians[r], p, 2, 0, columns);
        }
        if (response_jacobian) {
          const std::complex<double> columns[2] = {constant[r] / d * factor, kI * constant[r] / d * factor};
          write_rows(response_jacobian, p, width, 2 * r, columns);
        }
      }
      if (background_) {
        const std::size_t g = static_cast<std::size_t>(point.window);
        const double* b = y + 2 * modes + 4 * g;
        const double u = window_position(windows_[g], point.hz);
        h += height[g] * (std::complex<double>(b[0], b[1]) + u * std::complex<double>(b[2], b[3]));
        if (response_jacobian) {
          const std::complex<double> columns[4] = {height[g] * factor, kI * height[g] * factor, u * height[g] * factor,
                                                   kI * u * height[g] * factor};
          write_rows(response_jacobian, p, width, 2 * modes + 4 * g, columns);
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
  std::size_t response_;
  const Scales& scales_;
  const std::vector<IdentifiedMode>& windows_;
  bool background_;
};

// The relative residual (rms of the weighted errors) over the points of every response, and
// over each window's points alone (indexed as `modes`, whose windows the points' are): one pass.
struct WeightedResidual {
  double rms = 0.0;
  std::vector<double> by_window;
};
WeightedResidual rms_weighted(const std::vector<std::vector<Point>>& responses, const std::vector<IdentifiedMode>& modes,
                              FrfQuantity quantity) {
  double sum = 0.0;
  std::size_t count = 0;
  std::vector<double> window_sum(modes.size(), 0.0);
  std::vector<std::size_t> window_count(modes.size(), 0);
  for (std::size_t j = 0; j < responses.size(); ++j) {
    for (const Point& p : responses[j]) {
      const double e = std::norm((modal_model_value(modes, quantity, p.hz, j) - p.measured) * p.weight);
      sum += e;
      window_sum[static_cast<std::size_t>(p.window)] += e;
      window_count[static_cast<std::size_t>(p.window)] += 1;
    }
    count += responses[j].size();
  }
  WeightedResidual r;
  r.rms = std::sqrt(sum / static_cast<double>(count));
  for (std::size_t g = 0; g < modes.size(); ++g) {
    r.by_window.push_back(window_count[g] > 0 ? std::sqrt(window_sum[g] / static_cast<double>(window_count[g])) : 0.0);
  }
  return r;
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

std::complex<double> modal_model_value(const std::vector<IdentifiedMode>& modes, FrfQuantity quantity, double frequency_hz,
                                       std::size_t response) {
  const double w = kTwoPi * frequency_hz;
  std::complex<double> h = 0.0;
  for (const IdentifiedMode& m : modes) {
    if (response >= m.responses.size()) throw std::invalid_argument("modal_model_value: no such response");
    h += mode_term(m, response, w);
  }
  const int g = window_of(modes, frequency_hz);
  if (g >= 0) {
    const ModalResidue& b = modes[static_cast<std::size_t>(g)].responses[response];
    h += b.background_m_per_n + window_position(modes[static_cast<std::size_t>(g)], frequency_hz) * b.background_slope_m_per_n;
  }
  return i_omega_power(w, power_of_i_omega(quantity)) * h;
}

namespace {

// One fit of the modes of `peaks` (steps 3-5 of fit_modes): fills the summary's modes, points,
// residuals, iterations and covariance note; `weak` gets, per peak, whether its mode ended
// explaining less than kMinOwnShare of the response at its own frequency in every response (or
// at critical damping): a hump of the response between anti-resonances, not a resonance. Unless
// `last_round`, a fit with weak and strong modes is to be done again without the weak ones,
// and gets no standard errors.
struct PeakFit {
  ModalFitStatus status = ModalFitStatus::kFailed;
  std::string message;
  std::vector<bool> weak;
};

// A Jacobian whose singular values fall below this fraction of its largest is rank deficient:
// Ceres' default for its dense SVD (1e-14 on the eigenvalues of J'J), the one-response rule.
constexpr double kMinSingularValueRatio = 1e-7;

bool full_rank(const Eigen::MatrixXd& r) {
  if (r.rows() < r.cols() || r.cols() == 0) return r.cols() == 0;
  const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(r).singularValues();
  return sigma.size() > 0 && sigma(0) > 0.0 && sigma(sigma.size() - 1) >= kMinSingularValueRatio * sigma(0);
}

// The modes' blocks of Ceres' covariance (dense SVD of the Jacobian for one response; sparse QR
// for several, which uses the responses' block structure in its ordering).
std::optional<std::vector<Eigen::Matrix2d>> ceres_mode_covariance(ceres::Problem& problem,
                                                                  const std::vector<double*>& mode_blocks, bool dense) {
  ceres::Covariance::Options covariance_options;
  covariance_options.algorithm_type = dense ? ceres::DENSE_SVD : ceres::SPARSE_QR;
  covariance_options.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  covariance_options.null_space_rank = -1;  // refuse, rather than pseudo-invert, a rank-deficient fit
  ceres::Covariance covariance(covariance_options);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (const double* x : mode_blocks) pairs.emplace_back(x, x);
  if (!covariance.Compute(pairs, &problem)) return std::nullopt;
  std::vector<Eigen::Matrix2d> out;
  for (const double* x : mode_blocks) {
    Eigen::Matrix<double, 2, 2, Eigen::RowMajor> c;
    if (!covariance.GetCovarianceBlock(x, x, c.data())) return std::nullopt;
    out.emplace_back(c);
  }
  return out;
}

// The same blocks from the structure of a fit of several responses: response j's residuals
// depend on the modes' parameters (columns J_m) and its own (J_j) alone, so the modes' block of
// (J'J)^-1 is the inverse of sum_j J_m,j' (I - P_j) J_m,j, P_j the projection on J_j's columns.
// Each J_j is reduced by a Householder QR (its Q' applied to J_m,j; the rows beyond J_j's rank
// are what the projection leaves), the reduced rows of all responses by a running QR, and the
// inverse taken by an SVD of the small triangle. QR, not normal equations: the conditioning is
// J's, not its square. With Ceres' sparse QR of the whole Jacobian a ten-response fit took four
// times as long and eight times the memory (docs/performance.md).
std::optional<std::vector<Eigen::Matrix2d>> response_block_covariance(const std::vector<const FrfCost*>& costs,
                                                                      const std::vector<double*>& mode_blocks,
                                                                      const std::vector<double*>& response_blocks) {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const std::size_t modes = mode_blocks.size();
  const auto mode_columns = static_cast<Eigen::Index>(2 * modes);
  Eigen::MatrixXd reduced(0, mode_columns);  // the upper triangle of the modes' reduced rows so far
  for (std::size_t j = 0; j < costs.size(); ++j) {
    const FrfCost& cost = *costs[j];
    const auto rows = static_cast<Eigen::Index>(cost.num_residuals());
    const auto own = static_cast<Eigen::Index>(cost.response_block_size());
    if (rows <= own) return std::nullopt;
    std::vector<const double*> parameters(mode_blocks.begin(), mode_blocks.end());
    parameters.push_back(response_blocks[j]);
    std::vector<RowMajor> jacobians(modes + 1);
    std::vector<double*> jacobian_rows;
    for (std::size_t r = 0; r <= modes; ++r) {
      jacobians[r].resize(rows, r < modes ? 2 : own);
      jacobian_rows.push_back(jacobians[r].data());
    }
    Eigen::VectorXd residuals(rows);
    if (!cost.Evaluate(parameters.data(), residuals.data(), jacobian_rows.data())) return std::nullopt;
    Eigen::MatrixXd jm(rows, mode_columns);
    for (std::size_t r = 0; r < modes; ++r) jm.middleCols(static_cast<Eigen::Index>(2 * r), 2) = jacobians[r];
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr{Eigen::MatrixXd(jacobians[modes])};
    if (!full_rank(qr.matrixQR().topRows(own).triangularView<Eigen::Upper>())) return std::nullopt;
    const Eigen::MatrixXd rotated = qr.householderQ().adjoint() * jm;
    Eigen::MatrixXd stacked(reduced.rows() + rows - own, mode_columns);
    stacked << reduced, rotated.bottomRows(rows - own);
    const Eigen::HouseholderQR<Eigen::MatrixXd> step(stacked);
    const Eigen::Index kept = std::min(stacked.rows(), mode_columns);
    reduced = step.matrixQR().topRows(kept).triangularView<Eigen::Upper>();
  }
  if (!full_rank(reduced)) return std::nullopt;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(reduced, Eigen::ComputeFullV);
  const Eigen::MatrixXd& v = svd.matrixV();
  const Eigen::MatrixXd inverse = v * svd.singularValues().cwiseAbs2().cwiseInverse().asDiagonal() * v.transpose();
  std::vector<Eigen::Matrix2d> out;
  for (std::size_t r = 0; r < modes; ++r) {
    out.emplace_back(inverse.block<2, 2>(static_cast<Eigen::Index>(2 * r), static_cast<Eigen::Index>(2 * r)));
  }
  return out;
}

constexpr double kMinOwnShare = 0.1;
constexpr std::size_t kMinWindowSide = 4;

// The frequencies (Hz) and the peak indicator of the band: the responses' magnitudes, each
// relative to its largest, summed.
struct Band {
  std::vector<double> hz;
  std::vector<double> indicator;
  std::vector<std::vector<Point>> responses;  // [response][point], the same frequencies in each
};

PeakFit fit_peaks(const Band& band, const std::vector<Peak>& peaks, const ModalFitOptions& options,
                  const std::vector<MeasuredFrf>& frfs, bool last_round, ModalFitSummary& summary) {
  PeakFit fit;
  const auto finish = [&](ModalFitStatus status, std::string message) {
    fit.status = status;
    fit.message = std::move(message);
    return fit;
  };
  const std::size_t response_count = band.responses.size();
  const FrfQuantity quantity = frfs.front().quantity;
  std::vector<IdentifiedMode> start;
  for (const Peak& p : peaks) {
    IdentifiedMode m = starting_mode(band.hz, band.indicator, band.responses, p);
    // The window: `window_half_widths` half-power half-widths either side of the peak, within
    // the band, and at least kMinWindowSide points either side of the top: on a grid coarser
    // than the peak its eight parameters (the mode's and the background's) need the points.
    const std::size_t below = p.index - std::min(p.index, kMinWindowSide);
    const std::size_t above = std::min(band.hz.size() - 1, p.index + kMinWindowSide);
    const double half = std::max(options.window_half_widths * m.damping_ratio * m.frequency_hz,
                                 1.0001 * std::max(m.peak_hz - band.hz[below], band.hz[above] - m.peak_hz));
    m.window_low_hz = std::max(summary.low_hz, m.peak_hz - half);
    m.window_high_hz = std::min(summary.high_hz, m.peak_hz + half);
    start.push_back(m);
  }

  // 3. The points that fit the modes: those in a window, each counting by its error relative
  // to the size of its response there, the larger of the measured magnitude and the sum of the
  // magnitudes of the modes' terms at the starting values. Not the measured magnitude alone:
  // at an anti-resonance the modes' terms cancel, the measured value falls to nearly nothing,
  // and its relative error would let the few points there decide the fit.
  std::vector<std::vector<Point>> points(response_count);
  summary.points = 0;
  for (std::size_t j = 0; j < response_count; ++j) {
    for (Point p : band.responses[j]) {
      p.window = window_of(start, p.hz);
      if (p.window < 0) continue;
      double size = 0.0;
      for (const IdentifiedMode& m : start) size += std::abs(mode_term(m, j, p.omega));
      p.weight = 1.0 / std::max(std::abs(p.to_quantity) * size, std::abs(p.measured));
      points[j].push_back(p);
    }
    summary.points += points[j].size();
  }
  const std::size_t modes = start.size();
  const std::size_t block = (options.background_terms ? 6 : 2) * modes;  // a response's own parameters
  const std::size_t parameter_count = 2 * modes + response_count * block;
  if (2 * summary.points <= parameter_count) {
    return finish(ModalFitStatus::kFailed, std::to_string(summary.points) + " points in the windows of " +
                                               std::to_string(modes) + " modes, too few for " +
                                               std::to_string(parameter_count) +
                                               " parameters (a grid too coarse for the peaks: widen --window)");
  }
  // Each response's residuals touch the modes' 2 M parameters and its own: the Jacobian Ceres
  // keeps, and the work of one iteration (its QR, or with several responses the Schur
  // complement of each response's block, then the modes' system).
  const double touched = static_cast<double>(2 * modes + block);
  const double entries = 2.0 * static_cast<double>(summary.points) * touched;
  const double operations = entries * touched + std::pow(2.0 * static_cast<double>(modes), 3);
  if (entries > kMaxJacobianEntries || operations > kMaxOperationsPerIteration) {
    std::string files = frfs.front().origin;
    if (frfs.size() > 1) files += " and " + std::to_string(frfs.size() - 1) + " more responses";
    throw InputError(files + ": " + std::to_string(summary.points) + " points and " + std::to_string(modes) +
                     " modes make a Jacobian of " + format_number(entries) + " numbers and " + format_number(operations) +
                     " operations an iteration (allowed: " + format_number(kMaxJacobianEntries) + " and " +
                     format_number(kMaxOperationsPerIteration) +
                     "; narrow --band or --window, or fit fewer modes with --modes)");
  }
  summary.initial_rms_relative_residual = rms_weighted(points, start, quantity).rms;

  // 4. The fit.
  Scales scales;
  scales.constant.assign(response_count, {});
  scales.height.assign(response_count, {});
  // Every parameter in one buffer, the modes' blocks first, then the responses': Ceres orders
  // the blocks of an elimination group by their addresses, so these follow the blocks' order
  // whatever the heap's layout (blocks allocated one by one made the last three or four digits
  // of a fit of several responses depend on it, e.g. on the length of an output path).
  std::vector<double> parameters(2 * modes + response_count * block, 0.0);
  const auto x = [&](std::size_t r) { return parameters.data() + 2 * r; };
  const auto y = [&](std::size_t j) { return parameters.data() + 2 * modes + j * block; };
  for (std::size_t r = 0; r < modes; ++r) {
    scales.hz.push_back(start[r].frequency_hz);
    x(r)[0] = 1.0;
    x(r)[1] = start[r].damping_ratio;
    // A point at a node of a mode starts with a constant near zero; its scale is kept to a
    // thousandth of the mode's largest so that the parameters stay of order one.
    double largest = 0.0;
    for (const ModalResidue& a : start[r].responses) largest = std::max(largest, std::abs(a.modal_constant));
    for (std::size_t j = 0; j < response_count; ++j) {
      const std::complex<double> a = start[r].responses[j].modal_constant;
      const double scale = std::max(std::abs(a), 1e-3 * largest);
      scales.constant[j].push_back(scale);
      scales.height[j].push_back(scale / (2.0 * start[r].damping_ratio * std::pow(kTwoPi * start[r].frequency_hz, 2)));
      y(j)[2 * r] = a.real() / scale;
      y(j)[2 * r + 1] = a.imag() / scale;
    }
  }
  detail::quiet_ceres_logging();
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::vector<double*> blocks;
  for (std::size_t r = 0; r < modes; ++r) blocks.push_back(x(r));
  blocks.push_back(nullptr);
  std::vector<const FrfCost*> costs;  // owned by the problem
  for (std::size_t j = 0; j < response_count; ++j) {
    blocks.back() = y(j);
    costs.push_back(new FrfCost(points[j], j, scales, start, options.background_terms));
    problem.AddResidualBlock(const_cast<FrfCost*>(costs.back()), nullptr, blocks);
  }
  for (std::size_t r = 0; r < modes; ++r) {
    problem.SetParameterLowerBound(x(r), 0, summary.low_hz / scales.hz[r]);
    problem.SetParameterUpperBound(x(r), 0, summary.high_hz / scales.hz[r]);
    problem.SetParameterLowerBound(x(r), 1, kMinDampingRatio);
    problem.SetParameterUpperBound(x(r), 1, kMaxDampingRatio);
  }
  ceres::Solver::Options solver;
  if (response_count == 1) {
    solver.linear_solver_type = ceres::DENSE_QR;
  } else {
    solver.linear_solver_type = ceres::DENSE_SCHUR;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (std::size_t j = 0; j < response_count; ++j) ordering->AddElementToGroup(y(j), 0);
    for (std::size_t r = 0; r < modes; ++r) ordering->AddElementToGroup(x(r), 1);
    solver.linear_solver_ordering = ordering;
  }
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
  for (std::size_t r = 0; r < modes; ++r) {
    IdentifiedMode m = start[r];
    m.frequency_hz = scales.hz[r] * x(r)[0];
    m.damping_ratio = x(r)[1];
    for (std::size_t j = 0; j < response_count; ++j) {
      ModalResidue& a = m.responses[j];
      a.modal_constant = scales.constant[j][r] * std::complex<double>(y(j)[2 * r], y(j)[2 * r + 1]);
      if (options.background_terms) {
        const double* b = y(j) + 2 * modes + 4 * r;
        a.background_m_per_n = scales.height[j][r] * std::complex<double>(b[0], b[1]);
        a.background_slope_m_per_n = scales.height[j][r] * std::complex<double>(b[2], b[3]);
      }
    }
    summary.modes.push_back(m);
  }
  // Modes in peak order here (fit.weak follows it); fit_modes sorts them by frequency.
  const int n = power_of_i_omega(quantity);
  for (const IdentifiedMode& m : summary.modes) {
    const double omega_r = kTwoPi * m.frequency_hz;
    double share = 0.0;  // the largest, over the responses, of the mode's part at its frequency
    for (std::size_t j = 0; j < response_count; ++j) {
      const double own = std::abs(mode_term(m, j, omega_r)) * std::abs(i_omega_power(omega_r, n));
      const double total = std::abs(modal_model_value(summary.modes, quantity, m.frequency_hz, j));
      share = std::max(share, own / total);
    }
    fit.weak.push_back(!(share >= kMinOwnShare) || m.damping_ratio >= 0.999 * kMaxDampingRatio);
  }
  const bool refit = !last_round && std::count(fit.weak.begin(), fit.weak.end(), true) > 0 &&
                     std::count(fit.weak.begin(), fit.weak.end(), false) > 0;
  if (!refit) {
    const std::size_t residual_count = 2 * summary.points;
    const double variance = 2.0 * ceres_summary.final_cost / static_cast<double>(residual_count - parameter_count);
    // Each mode's 2 x 2 covariance block (scaled frequency, damping ratio), or none for a
    // rank-deficient Jacobian.
    std::optional<std::vector<Eigen::Matrix2d>> mode_covariance;
    const bool by_blocks = response_count > 1 && options.covariance == FitCovariance::kResponseBlocks;
    const std::string method = by_blocks ? "covariance from the Jacobian's response blocks (a QR of each, an SVD of the "
                                           "modes' remainder)"
                               : response_count == 1 ? "Ceres covariance (dense SVD)"
                                                     : "Ceres covariance (sparse QR)";
    if (status != ModalFitStatus::kFailed) {
      std::vector<double*> mode_blocks, response_blocks;
      for (std::size_t r = 0; r < modes; ++r) mode_blocks.push_back(x(r));
      for (std::size_t j = 0; j < response_count; ++j) response_blocks.push_back(y(j));
      mode_covariance = by_blocks ? response_block_covariance(costs, mode_blocks, response_blocks)
                                  : ceres_mode_covariance(problem, mode_blocks, response_count == 1);
    }
    summary.covariance_note = mode_covariance
                                  ? method + " times the residual variance " + format_number(variance) + " (" +
                                        std::to_string(residual_count - parameter_count) + " degrees of freedom)"
                                  : "the fit's Jacobian is rank deficient (two modes on one peak, or a mode the data do "
                                    "not determine): no standard errors";
    for (std::size_t r = 0; r < modes && mode_covariance; ++r) {
      const Eigen::Matrix2d& c = (*mode_covariance)[r];
      summary.modes[r].frequency_se_hz = scales.hz[r] * std::sqrt(std::max(0.0, variance * c(0, 0)));
      summary.modes[r].damping_ratio_se = std::sqrt(std::max(0.0, variance * c(1, 1)));
    }
  }
  const WeightedResidual residual = rms_weighted(points, summary.modes, quantity);
  summary.rms_relative_residual = residual.rms;
  for (std::size_t r = 0; r < modes; ++r) summary.modes[r].window_rms_relative_residual = residual.by_window[r];
  return finish(status, ceres_summary.message);
}

}  // namespace

ModalFitSummary fit_modes(const MeasuredFrf& frf, const ModalFitOptions& options) {
  return fit_modes(std::vector<MeasuredFrf>{frf}, options);
}

ModalFitSummary fit_modes(const std::vector<MeasuredFrf>& frfs, const ModalFitOptions& options) {
  const auto began = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw InputError(error);
  if (frfs.empty()) throw std::invalid_argument("fit_modes: at least one response");
  const MeasuredFrf& first = frfs.front();
  for (const MeasuredFrf& frf : frfs) {
    if (frf.frequency_hz.size() != frf.value.size()) throw std::invalid_argument("fit_modes: as many values as frequencies");
    if (frf.quantity != first.quantity) {
      throw InputError(frf.origin + ": quantity " + std::string(core::name_of(frf.quantity)) + ", and " + first.origin + ": " +
                       std::string(core::name_of(first.quantity)) + " (allowed: responses of one quantity, fitted together)");
    }
    if (frf.frequency_hz != first.frequency_hz) {
      throw InputError(frf.origin + ": its frequencies are not those of " + first.origin +
                       " (allowed: responses on one grid, as one analyser set-up measures them)");
    }
  }

  // 1. The points of the band: above 0 Hz, where no response is zero.
  Band band;
  band.responses.resize(frfs.size());
  const int n = power_of_i_omega(first.quantity);
  for (std::size_t k = 0; k < first.frequency_hz.size(); ++k) {
    const double hz = first.frequency_hz[k];
    if (hz < options.low_hz || hz > options.high_hz || hz <= 0.0) continue;
    if (std::any_of(frfs.begin(), frfs.end(), [&](const MeasuredFrf& f) { return std::abs(f.value[k]) == 0.0; })) continue;
    band.hz.push_back(hz);
    for (std::size_t j = 0; j < frfs.size(); ++j) {
      Point p;
      p.hz = hz;
      p.omega = kTwoPi * hz;
      p.measured = frfs[j].value[k];
      p.to_quantity = i_omega_power(p.omega, n);
      band.responses[j].push_back(p);
    }
  }
  if (band.hz.size() < kMinFrfPoints) {
    throw InputError(first.origin + ": " + std::to_string(band.hz.size()) + " usable points in the band " +
                     format_number(options.low_hz) + "-" + format_number(options.high_hz) + " Hz (above 0 Hz, with a non-zero value" +
                     (frfs.size() > 1 ? " in every response" : "") + "; allowed: at least " + std::to_string(kMinFrfPoints) + ")");
  }
  band.indicator.assign(band.hz.size(), 0.0);
  for (const std::vector<Point>& response : band.responses) {
    double largest = 0.0;
    for (const Point& p : response) largest = std::max(largest, std::abs(p.measured));
    for (std::size_t k = 0; k < response.size(); ++k) band.indicator[k] += std::abs(response[k].measured) / largest;
  }
  ModalFitSummary summary;
  summary.low_hz = band.hz.front();
  summary.high_hz = band.hz.back();
  const auto finish = [&](ModalFitStatus status, std::string message) {
    summary.status = status;
    summary.message = std::move(message);
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
    return summary;
  };

  // 2. The peaks and the starting values.
  std::vector<Peak> peaks = find_peaks(band.indicator, options.min_prominence);
  summary.peaks_found = peaks.size();
  const std::string where = format_number(summary.low_hz) + "-" + format_number(summary.high_hz) + " Hz";
  if (peaks.empty() || (options.mode_count > 0 && static_cast<int>(peaks.size()) < options.mode_count)) {
    return finish(ModalFitStatus::kNoPeaks, std::to_string(peaks.size()) + " peaks in " + where + " stand out by a factor " +
                                                format_number(options.min_prominence) +
                                                (options.mode_count > 0 ? ", fewer than the " + std::to_string(options.mode_count) + " asked for" : "") +
                                                " (lower --min-prominence, or widen --band)");
  }
  if (options.mode_count > 0) {
    std::stable_sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.prominence > b.prominence; });
    peaks.resize(static_cast<std::size_t>(options.mode_count));
    std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.index < b.index; });
  } else if (static_cast<int>(peaks.size()) > kMaxFittedModes) {
    return finish(ModalFitStatus::kFailed, std::to_string(peaks.size()) + " peaks in " + where + " stand out by a factor " +
                                               format_number(options.min_prominence) + ", more than the " +
                                               std::to_string(kMaxFittedModes) +
                                               " one fit takes (noise? raise --min-prominence, give --modes, or narrow --band)");
  }
  // A peak whose mode explains little of the response at its own frequency is dropped and the
  // others fitted again, until every mode is a resonance of the data.
  for (int round = 1;; ++round) {
    summary.modes.clear();
    const PeakFit fit = fit_peaks(band, peaks, options, frfs, round == kMaxFitRounds, summary);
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
      return finish(ModalFitStatus::kNoPeaks, "no peak in " + where + " is a resonance: each fitted mode explained less than " +
                                                  format_number(100.0 * kMinOwnShare) + " % of the response at its own frequency");
    }
    return finish(fit.status, fit.message);
  }
}

}  // namespace evovox::resonance
