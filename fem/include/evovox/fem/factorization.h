#pragma once
// Sparse Cholesky factorization of one symmetric sparsity pattern factorized many times:
// analysed once (fill-reducing ordering, symbolic factor), then new values factorized and
// solved. Factorization is the interface; make_factorization() picks an implementation:
// CHOLMOD's own (simplicial or supernodal, LL^T or LDL^T), or evovox's supernodal kernel on
// Eigen dense blocks over CHOLMOD's analysis (docs/performance.md says when each is faster).
//
// The matrix is given as the upper triangle in compressed-column form. An implementation only
// views the caller's pattern arrays, which must outlive it.

#include <memory>
#include <string_view>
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

struct FactorizationOptions {
  enum class Method {
    kAuto,        // CHOLMOD's own choice from the flop count per non-zero
    kSimplicial,  // CHOLMOD, column by column; fastest for small 2-D problems
    kSupernodal,  // CHOLMOD, dense BLAS blocks; fastest for large or 3-D problems
    // CHOLMOD's supernodal analysis, with the numeric factorization and the triangular solves
    // done by evovox on Eigen dense blocks: CHOLMOD's per-supernode BLAS calls cost more than
    // their arithmetic on the many small supernodes of 2-D meshes (docs/performance.md).
    // Needs Ordering::kNatural (a pre-permuted pattern) and LL^T.
    kSupernodalEigenBlocks,
  };
  Method method = Method::kAuto;
  // LDL^T (CHOLMOD simplicial only) instead of LL^T: works on indefinite matrices and exposes
  // the pivots, whose signs count eigenvalues below a shift (Sylvester's law of inertia).
  bool ldlt = false;
  // Fill-reducing ordering, found once by the analysis. kAmd: approximate minimum degree.
  // kMetis: METIS's nested dissection. kAmdOrMetis: both, CHOLMOD keeping the one whose factor
  // has fewer nonzeros (the analysis pays for both; on 3-D voxel meshes METIS's, on 2-D ones
  // AMD's, docs/performance.md). kNatural is for a pattern that was already permuted with
  // fill_reducing_permutation(): the factor is then L L^T = A itself, and triangular solves
  // with L and L^T need no permutation.
  enum class Ordering { kAmd, kMetis, kAmdOrMetis, kNatural };
  Ordering ordering = Ordering::kAmd;
};

// The ordering's name: amd, metis, amd-or-metis or natural.
std::string_view to_string(FactorizationOptions::Ordering ordering);

class Factorization {
 public:
  virtual ~Factorization() = default;
  // Numeric factorization of the matrix with the analysed pattern and `values`.
  virtual FactorizationStatus factorize(const double* values) = 0;
  // x = A^{-1} b for `columns` right-hand sides stored column after column (length size each).
  virtual void solve(const double* b, double* x, int columns = 1) = 0;
  // Only with natural ordering (else G would factor the permuted matrix). For a positive
  // definite matrix, A = G G^T with G = L (LL^T) or G = L D^{1/2} (LDL^T): x = G^{-1} b and
  // x = G^{-T} b.
  virtual void solve_lower(const double* b, double* x) = 0;
  virtual void solve_upper(const double* b, double* x) = 0;
  // With FactorizationOptions::ldlt: how many pivots of D are negative.
  virtual int negative_pivots() const = 0;
  // Non-zeros of the factor L (a measure of fill).
  virtual long factor_nonzeros() const = 0;
  virtual int size() const = 0;
};

// Throws std::invalid_argument for options that do not go together (the Eigen-block kernel
// with AMD ordering or LDL^T), std::runtime_error when CHOLMOD cannot analyse the pattern.
std::unique_ptr<Factorization> make_factorization(const CscPattern& pattern, const FactorizationOptions& options);

// A fill-reducing ordering of the pattern found by CHOLMOD: row k of the permuted matrix is row
// permutation[k]; `used` is the ordering kept (kAmd or kMetis).
struct FillReducingPermutation {
  std::vector<int> permutation;
  FactorizationOptions::Ordering used = FactorizationOptions::Ordering::kAmd;
};
// `ordering` kAmd, kMetis or kAmdOrMetis (kNatural: std::invalid_argument).
FillReducingPermutation fill_reducing_permutation(const CscPattern& pattern,
                                                  FactorizationOptions::Ordering ordering = FactorizationOptions::Ordering::kAmd);

}  // namespace evovox::fem
