// The CHOLMOD implementation of Factorization: CHOLMOD factorizes and solves.

#include <cassert>
#include <cmath>
#include <cstring>
#include <vector>

#include "cholmod_analysis.h"

namespace evovox::fem {
namespace {

cholmod_dense view_dense(const double* values, int rows, int columns) {
  cholmod_dense B{};
  B.nrow = static_cast<size_t>(rows);
  B.ncol = static_cast<size_t>(columns);
  B.nzmax = B.nrow * B.ncol;
  B.d = B.nrow;
  B.x = const_cast<double*>(values);
  B.xtype = CHOLMOD_REAL;
  B.dtype = CHOLMOD_DOUBLE;
  return B;
}

class CholmodFactorization final : public Factorization {
 public:
  CholmodFactorization(const CscPattern& pattern, const FactorizationOptions& options) : analysis_(pattern, options) {}
  ~CholmodFactorization() override {
    cholmod_free_dense(&x_, &analysis_.common);
    cholmod_free_dense(&y_, &analysis_.common);
    cholmod_free_dense(&e_, &analysis_.common);
  }
  FactorizationStatus factorize(const double* values) override;
  void solve(const double* b, double* x, int columns) override;
  void solve_lower(const double* b, double* x) override;
  void solve_upper(const double* b, double* x) override;
  int negative_pivots() const override;
  long factor_nonzeros() const override { return analysis_.factor_nonzeros(); }
  int size() const override { return analysis_.pattern.size; }

 private:
  CholmodAnalysis analysis_;
  cholmod_dense* x_ = nullptr;  // reused solve workspaces, owned by CHOLMOD
  cholmod_dense* y_ = nullptr;
  cholmod_dense* e_ = nullptr;
  std::vector<double> inverse_sqrt_pivots_;  // D^{-1/2} of an LDL^T factor
  std::vector<double> scaled_;               // scratch for solve_upper
};

FactorizationStatus CholmodFactorization::factorize(const double* values) {
  keep_libraries_single_threaded();
  cholmod_sparse& A = analysis_.matrix;
  A.x = const_cast<double*>(values);
  A.xtype = CHOLMOD_REAL;
  cholmod_common& c = analysis_.common;
  const int ok = cholmod_factorize(&A, analysis_.factor, &c);
  A.xtype = CHOLMOD_PATTERN;
  A.x = nullptr;
  if (!ok || c.status < CHOLMOD_OK) return FactorizationStatus::kFailure;
  if (c.status == CHOLMOD_NOT_POSDEF || analysis_.factor->minor < analysis_.factor->n) {
    return FactorizationStatus::kNotPositiveDefinite;
  }
  const cholmod_factor* L = analysis_.factor;
  if (!L->is_ll) {
    // Keep D^{-1/2} for the symmetric solves; a non-positive pivot means A is indefinite,
    // which only the Sturm count (negative_pivots) may use.
    const int* p = static_cast<const int*>(L->p);
    const double* values = static_cast<const double*>(L->x);
    inverse_sqrt_pivots_.resize(L->n);
    for (size_t j = 0; j < L->n; ++j) {
      const double d = values[p[j]];
      inverse_sqrt_pivots_[j] = d > 0.0 ? 1.0 / std::sqrt(d) : 0.0;
    }
  }
  return FactorizationStatus::kSuccess;
}

void CholmodFactorization::solve_lower(const double* b, double* x) {
  cholmod_dense B = view_dense(b, analysis_.pattern.size, 1);
  const int ok = cholmod_solve2(CHOLMOD_L, analysis_.factor, &B, nullptr, &x_, nullptr, &y_, &e_,
                                &analysis_.common);
  assert(ok);
  (void)ok;
  const double* solved = static_cast<const double*>(x_->x);
  if (analysis_.factor->is_ll) {
    std::memcpy(x, solved, sizeof(double) * B.nzmax);
  } else {
    for (int i = 0; i < analysis_.pattern.size; ++i) x[i] = solved[i] * inverse_sqrt_pivots_[static_cast<size_t>(i)];
  }
}

void CholmodFactorization::solve_upper(const double* b, double* x) {
  if (!analysis_.factor->is_ll) {
    scaled_.resize(static_cast<size_t>(analysis_.pattern.size));
    for (int i = 0; i < analysis_.pattern.size; ++i) {
      scaled_[static_cast<size_t>(i)] = b[i] * inverse_sqrt_pivots_[static_cast<size_t>(i)];
    }
    b = scaled_.data();
  }
  cholmod_dense B = view_dense(b, analysis_.pattern.size, 1);
  const int ok = cholmod_solve2(CHOLMOD_Lt, analysis_.factor, &B, nullptr, &x_, nullptr, &y_, &e_,
                                &analysis_.common);
  assert(ok);
  (void)ok;
  std::memcpy(x, x_->x, sizeof(double) * B.nzmax);
}

void CholmodFactorization::solve(const double* b, double* x, int columns) {
  cholmod_dense B = view_dense(b, analysis_.pattern.size, columns);
  const int ok = cholmod_solve2(CHOLMOD_A, analysis_.factor, &B, nullptr, &x_, nullptr, &y_, &e_,
                                &analysis_.common);
  assert(ok && "cholmod_solve2 failed on a successful factorization");
  (void)ok;
  std::memcpy(x, x_->x, sizeof(double) * B.nzmax);
}

int CholmodFactorization::negative_pivots() const {
  const cholmod_factor* L = analysis_.factor;
  assert(!L->is_ll && !L->is_super && "negative_pivots needs a simplicial LDL^T factor");
  const int* p = static_cast<const int*>(L->p);
  const double* values = static_cast<const double*>(L->x);
  int count = 0;
  for (size_t j = 0; j < L->n; ++j) {
    if (values[p[j]] < 0.0) ++count;
  }
  return count;
}

}  // namespace

std::unique_ptr<Factorization> make_cholmod_factorization(const CscPattern& pattern, const FactorizationOptions& options) {
  return std::make_unique<CholmodFactorization>(pattern, options);
}

}  // namespace evovox::fem
