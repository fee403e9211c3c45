#pragma once
// The shift-inverted pencil in symmetric standard form, as Spectra's operator concept wants it
// (rows, cols, perform_op): with K - sigma M = L L^T, C = L^{-1} M L^{-T} has eigenvalues
// theta = 1 / (lambda - sigma) and eigenvectors y = L^T phi. Lanczos on C needs only Euclidean
// inner products, where the generalized form needs an M product for each of them.

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "evovox/fem/factorization.h"

namespace evovox::fem {

using SparseMap = Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int>>;

class SymmetricShiftInvertOperator {
 public:
  using Scalar = double;
  // `factor` holds L of K - sigma M (natural ordering); `mass` is M's upper triangle. Counts
  // every application in `applications`.
  SymmetricShiftInvertOperator(Factorization& factor, const SparseMap& mass, int& applications)
      : factor_(&factor), mass_(&mass), applications_(&applications), a_(factor.size()), b_(factor.size()) {}

  Eigen::Index rows() const { return factor_->size(); }
  Eigen::Index cols() const { return factor_->size(); }
  // y = L^{-1} M L^{-T} x. Spectra calls this const; the scratch vectors are the operator's own.
  void perform_op(const double* x, double* y) const {
    factor_->solve_upper(x, a_.data());
    b_.noalias() = mass_->selfadjointView<Eigen::Upper>() * a_;
    factor_->solve_lower(b_.data(), y);
    ++*applications_;
  }

 private:
  Factorization* factor_;
  const SparseMap* mass_;
  int* applications_;
  mutable Eigen::VectorXd a_, b_;
};

}  // namespace evovox::fem
