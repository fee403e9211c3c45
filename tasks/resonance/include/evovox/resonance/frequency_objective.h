#pragma once
// The seed's tuning objective (7.3.3) as one implementation for every optimizer: the weighted
// squared relative error of the lowest frequencies against their targets,
//   S = sum_i w_i E_i^2,  E_i = (f_i - t_i) / t_i,
// plus, when frequency bands are to be avoided, a penalty for every solved mode inside one,
//   P = W sum_i sum_b (min(f_i - a'_b, b'_b - f_i) / m_b)^2 for a'_b < f_i < b'_b,
// m_b = (a_b + b_b) / 2, over the band widened by a margin mu m_b on each side (a' = a - mu m,
// b' = b + mu m): the squared relative distance to the nearer edge, zero with zero slope at the
// edges, so the loss L = S + P stays continuously differentiable. The weight W = 1000 makes a
// mode inside the band cost far more than the error it saves (an optimum settles within about
// 1e-5 m of the widened band's edge) and the margin mu = 1e-3 keeps that point outside the band
// itself. Its fitness 1 / max(L, 1e-30) for the
// evolutionary engines, its gradient through the eigenvalue sensitivities of continuous
// materials for the gradient methods, and its residuals sqrt(w_i) E_i for least squares and
// calibration.

#include <vector>

#include <Eigen/Core>

namespace evovox::resonance {

inline constexpr double kBandWeight = 1000.0;
inline constexpr double kBandMargin = 1e-3;

// No natural frequency may lie in [low_hz, high_hz].
struct FrequencyBand {
  double low_hz = 0.0;
  double high_hz = 0.0;
  bool contains(double frequency_hz) const { return frequency_hz >= low_hz && frequency_hz <= high_hz; }
  bool operator==(const FrequencyBand&) const = default;
};
// "A:B" in Hz (A < B, both > 0); throws InputError naming `field`.
FrequencyBand parse_band(const std::string& text, const std::string& field);

// sum_i w_i E_i^2 over the entries both vectors have.
double weighted_squared_error(const std::vector<double>& relative_errors, const std::vector<double>& weights);
// 1 / max(S, 1e-30): a perfect match would be infinite, so the sum is floored (fitness 1e30).
double resonance_fitness(const std::vector<double>& relative_errors, const std::vector<double>& weights);

class FrequencyObjective {
 public:
  // Throws InputError unless there are as many weights as targets, targets are > 0 and
  // weights >= 0.
  // Bands must have 0 < low < high.
  FrequencyObjective(std::vector<double> targets_hz, std::vector<double> weights, std::vector<FrequencyBand> bands = {});

  int modes() const { return static_cast<int>(targets_hz_.size()); }
  const std::vector<double>& targets_hz() const { return targets_hz_; }
  const std::vector<double>& weights() const { return weights_; }
  const std::vector<FrequencyBand>& bands() const { return bands_; }

  // E_i for the first modes() frequencies (a broken invariant if fewer are given).
  std::vector<double> relative_errors(const std::vector<double>& frequencies_hz) const;
  // S from the relative errors, and the fitness 1 / max(S, 1e-30) (1e30 for a perfect match).
  double weighted_squared_error(const std::vector<double>& relative_errors) const;
  double fitness(const std::vector<double>& relative_errors) const;

  // The band penalty P over every given frequency, and the loss L = S + P (S from the first
  // modes() frequencies). Without bands L is S, bit for bit.
  double band_penalty(const std::vector<double>& frequencies_hz) const;
  double loss(const std::vector<double>& frequencies_hz) const;
  // Frequencies of the given list inside a band (empty when none).
  std::vector<int> modes_in_bands(const std::vector<double>& frequencies_hz) const;

  // dL / d lambda_i for eigenvalues lambda_i = (2 pi f_i)^2, one per given frequency:
  //   2 w_i E_i / t_i * d f_i / d lambda_i (+ the band term),  d f / d lambda = 1 / (8 pi^2 f).
  std::vector<double> gradient_wrt_eigenvalues(const std::vector<double>& frequencies_hz) const;
  // dL / d x_v from d lambda_i / d x_v (rows: voxels, columns: the modes of frequencies_hz, at
  // least modes()).
  Eigen::VectorXd gradient(const std::vector<double>& frequencies_hz, const Eigen::MatrixXd& eigenvalue_sensitivities) const;

  // Least squares: r_i = sqrt(w_i) E_i for the targets, then the square root of each band term
  // (one per given frequency and band), so that sum r^2 = L; and d r / d lambda (rows: residuals,
  // columns: given frequencies).
  std::vector<double> residuals(const std::vector<double>& frequencies_hz) const;
  Eigen::MatrixXd residual_gradient_wrt_eigenvalues(const std::vector<double>& frequencies_hz) const;

 private:
  std::vector<double> targets_hz_;
  std::vector<double> weights_;
  std::vector<FrequencyBand> bands_;
};

// Smooths each pair of adjacent eigenvalues closer than `relative_gap` times their mean, so
// that a loss of sorted eigenvalues stays differentiable where two of them cross or coincide
// (a square section's bending pair), and an optimizer does not oscillate between the pair's
// branches. With m the pair's mean and d >= 0 its gap, the pair becomes
//   m -+ g(d) / 2,   g(d) = d for d >= delta,  g(d) = (d^2 + delta^2) / (2 delta) below,
// delta = relative_gap * m: g is C^1 and a function of d^2 near the crossing, so both new values
// are smooth symmetric functions of the pair (of its sum and squared difference), and their
// gradients need only the pair's summed sensitivity there, which is exact whatever basis of
// the pair the solver returned. Each moves by at most delta / 2. `eigenvalues` ascending, one
// column of `sensitivities` per eigenvalue (or none: values only). Returns the pairs smoothed
// (index of the lower one).
std::vector<int> smooth_close_pairs(std::vector<double>& eigenvalues, Eigen::MatrixXd& sensitivities,
                                    double relative_gap);

}  // namespace evovox::resonance
