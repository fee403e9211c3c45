#pragma once
// Modal Assurance Criterion: how alike two mode shapes are, from 0 (orthogonal) to 1 (parallel).

#include <Eigen/Core>

namespace evovox::fem {

// MAC(i, j) = (a_i . b_j)^2 / ((a_i . a_i)(b_j . b_j)) for the columns of `a` and `b`, which
// must have the same number of rows. Zero columns give 0.
Eigen::MatrixXd modal_assurance_criterion(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

// The same for complex shapes (measured ones, whose phases differ a little from point to point):
// |a_i^H b_j|^2 / ((a_i^H a_i)(b_j^H b_j)). For real shapes it equals the real form.
Eigen::MatrixXd complex_modal_assurance_criterion(const Eigen::MatrixXcd& a, const Eigen::MatrixXcd& b);

}  // namespace evovox::fem
