#pragma once
// A thin RAII wrapper over CHOLMOD for one symmetric sparsity pattern factorized many times:
// analyse once (fill-reducing ordering, symbolic factor), then factorize new values and solve.
//
// The matrix is given as the upper triangle in compressed-column form. The wrapper only views
// the caller's arrays, which must outlive it.

#include <memory>
#include <string>
#include <vector>

namespace evovox::fem {

struct CscPattern {
  int size = 0;
  const int* column_starts = nullptr;  // size + 1 entries
  const int* row_indices = nullptr;    // sorted within each column, rows <= column
};

enum class FactorizationStatus {
  kSuccess,
  kNotPositiveDefinite,  // LL^T met a non-positive pivot (the shift is above an eigenvalue)
  kFailure,              // out of memory or another CHOLMOD error
};

class SparseCholesky {
 public:
  struct Options {
    enum class Method {
      kAuto,        // CHOLMOD's own choice from the flop count per non-zero
      kSimplicial,  // column by column; fastest for small 2-D problems
      kSupernodal,  // dense BLAS blocks; fastest for large or 3-D problems
      // CHOLMOD's supernodal analysis and triangular solves, with the numeric factorization
      // done by evovox on Eigen dense blocks: CHOLMOD's per-supernode BLAS calls cost more than
      // their arithmetic on the many small supernodes of 2-D meshes (docs/performance.md).
      // Needs Ordering::kNatural (a pre-permuted pattern) and LL^T.
      kSupernodalEigenBlocks,
    };
    Method method = Method::kAuto;
    // LDL^T (simplicial only) instead of LL^T: works on indefinite matrices and exposes the
    // pivots, whose signs count eigenvalues below a shift (Sylvester's law of inertia).
    bool ldlt = false;
    // Fill-reducing ordering. kNatural is for a pattern that was already permuted with
    // fill_reducing_permutation(): the factor is then L L^T = A itself, and triangular solves
    // with L and L^T need no permutation.
    enum class Ordering { kAmd, kNatural };
    Ordering ordering = Ordering::kAmd;
  };

  explicit SparseCholesky(const CscPattern& pattern, const Options& options);
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  // Numeric factorization of the matrix with the analysed pattern and `values`.
  FactorizationStatus factorize(const double* values);
  // x = A^{-1} b for `columns` right-hand sides stored column after column (length size each).
  void solve(const double* b, double* x, int columns = 1);
  // Only with natural ordering (else G would factor the permuted matrix). For a positive
  // definite matrix, A = G G^T with G = L (LL^T) or
  // G = L D^{1/2} (LDL^T): x = G^{-1} b and x = G^{-T} b.
  void solve_lower(const double* b, double* x);
  void solve_upper(const double* b, double* x);
  // The AMD permutation CHOLMOD chose: row k of the permuted matrix is row perm[k] of A.
  std::vector<int> permutation() const;
  // With Options::ldlt: how many pivots of D are negative.
  int negative_pivots() const;
  // Non-zeros of the factor L (a measure of fill).
  long factor_nonzeros() const;
  bool is_supernodal() const;
  int size() const { return pattern_.size; }

 private:
  struct Impl;
  CscPattern pattern_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace evovox::fem
