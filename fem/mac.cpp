#include "evovox/fem/mac.h"

#include <cassert>
#include <complex>

namespace evovox::fem {
namespace {

// One form for real and complex shapes: a^H b is a^T b for real ones, and std::norm(x) is x^2.
template <typename Matrix>
Eigen::MatrixXd assurance(const Matrix& a, const Matrix& b) {
  assert(a.rows() == b.rows() && "mode sets must live on the same degrees of freedom");
  const Matrix cross = a.adjoint() * b;
  const Eigen::VectorXd norm_a = a.colwise().squaredNorm().transpose();
  const Eigen::VectorXd norm_b = b.colwise().squaredNorm().transpose();
  Eigen::MatrixXd mac(a.cols(), b.cols());
  for (Eigen::Index i = 0; i < a.cols(); ++i)
    for (Eigen::Index j = 0; j < b.cols(); ++j) {
      const double denominator = norm_a[i] * norm_b[j];
      mac(i, j) = denominator > 0.0 ? std::norm(cross(i, j)) / denominator : 0.0;
    }
  return mac;
}

}  // namespace

Eigen::MatrixXd modal_assurance_criterion(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return assurance(a, b); }

Eigen::MatrixXd complex_modal_assurance_criterion(const Eigen::MatrixXcd& a, const Eigen::MatrixXcd& b) {
  return assurance(a, b);
}

}  // namespace evovox::fem
