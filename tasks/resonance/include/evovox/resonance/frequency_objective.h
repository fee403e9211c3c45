#pragma once
// The seed's tuning objective (7.3.3) as one implementation for every optimizer: the weighted
// squared relative error of the lowest frequencies against their targets,
//   S = sum_i w_i E_i^2,  E_i = (f_i - t_i) / t_i,
// its fitness 1 / max(S, 1e-30) for the evolutionary engines, and its gradient through the
// eigenvalue sensitivities of continuous materials for the gradient methods.

#include <vector>

#include <Eigen/Core>

namespace evovox::resonance {

// sum_i w_i E_i^2 over the entries both vectors have.
double weighted_squared_error(const std::vector<double>& relative_errors, const std::vector<double>& weights);
// 1 / max(S, 1e-30): a perfect match would be infinite, so the sum is floored (fitness 1e30).
double resonance_fitness(const std::vector<double>& relative_errors, const std::vector<double>& weights);

class FrequencyObjective {
 public:
  // Throws InputError unless there are as many weights as targets, targets are > 0 and
  // weights >= 0.
  FrequencyObjective(std::vector<double> targets_hz, std::vector<double> weights);

  int modes() const { return static_cast<int>(targets_hz_.size()); }
  const std::vector<double>& targets_hz() const { return targets_hz_; }
  const std::vector<double>& weights() const { return weights_; }

  // E_i for the first modes() frequencies (a broken invariant if fewer are given).
  std::vector<double> relative_errors(const std::vector<double>& frequencies_hz) const;
  // S from the relative errors, and the fitness 1 / max(S, 1e-30) (1e30 for a perfect match).
  double weighted_squared_error(const std::vector<double>& relative_errors) const;
  double fitness(const std::vector<double>& relative_errors) const;

  // dS / d lambda_i for eigenvalues lambda_i = (2 pi f_i)^2:
  //   2 w_i E_i / t_i * d f_i / d lambda_i,  d f / d lambda = 1 / (8 pi^2 f).
  std::vector<double> gradient_wrt_eigenvalues(const std::vector<double>& frequencies_hz) const;
  // dS / d x_v from d lambda_i / d x_v (rows: voxels, columns: at least modes() modes).
  Eigen::VectorXd gradient(const std::vector<double>& frequencies_hz, const Eigen::MatrixXd& eigenvalue_sensitivities) const;

 private:
  std::vector<double> targets_hz_;
  std::vector<double> weights_;
};

}  // namespace evovox::resonance
