#include "evovox/fem/sparse_cholesky.h"

#include <cassert>
#include <cmath>
#include <vector>
#include <cstring>
#include <stdexcept>

#include <cholmod.h>

namespace evovox::fem {

struct SparseCholesky::Impl {
  cholmod_common common{};
  cholmod_sparse matrix{};
  cholmod_factor* factor = nullptr;
  cholmod_dense* x = nullptr;  // reused solve workspaces, owned by CHOLMOD
  cholmod_dense* y = nullptr;
  cholmod_dense* e = nullptr;
  std::vector<double> inverse_sqrt_pivots;  // D^{-1/2} of an LDL^T factor
  std::vector<double> scaled;                // scratch for solve_upper
};

SparseCholesky::SparseCholesky(const CscPattern& pattern, const Options& options)
    : pattern_(pattern), impl_(std::make_unique<Impl>()) {
  cholmod_common& c = impl_->common;
  cholmod_start(&c);
  c.print = 0;
  c.error_handler = nullptr;  // failures come back as status codes
  switch (options.method) {
    case Options::Method::kAuto: c.supernodal = CHOLMOD_AUTO; break;
    case Options::Method::kSimplicial: c.supernodal = CHOLMOD_SIMPLICIAL; break;
    case Options::Method::kSupernodal: c.supernodal = CHOLMOD_SUPERNODAL; break;
  }
  if (options.ldlt) {
    c.supernodal = CHOLMOD_SIMPLICIAL;
    c.final_ll = 0;
  } else {
    c.final_ll = 1;
  }
  // Only a plain AMD ordering: it is what CHOLMOD picks for these meshes anyway, and trying
  // METIS as well would double the one-off analysis time for no gain here.
  c.nmethods = 1;
  c.method[0].ordering = options.ordering == Options::Ordering::kNatural ? CHOLMOD_NATURAL : CHOLMOD_AMD;
  c.postorder = 1;

  cholmod_sparse& A = impl_->matrix;
  A.nrow = A.ncol = static_cast<size_t>(pattern.size);
  A.nzmax = static_cast<size_t>(pattern.column_starts[pattern.size]);
  A.p = const_cast<int*>(pattern.column_starts);
  A.i = const_cast<int*>(pattern.row_indices);
  A.nz = nullptr;
  A.x = nullptr;
  A.z = nullptr;
  A.stype = 1;  // upper triangle stored
  A.itype = CHOLMOD_INT;
  A.xtype = CHOLMOD_PATTERN;
  A.dtype = CHOLMOD_DOUBLE;
  A.sorted = 1;
  A.packed = 1;
  impl_->factor = cholmod_analyze(&A, &c);
  if (impl_->factor == nullptr) throw std::runtime_error("CHOLMOD could not analyse the stiffness pattern");
}

SparseCholesky::~SparseCholesky() {
  cholmod_common& c = impl_->common;

  cholmod_free_dense(&impl_->x, &c);
  cholmod_free_dense(&impl_->y, &c);
  cholmod_free_dense(&impl_->e, &c);
  cholmod_free_factor(&impl_->factor, &c);
  cholmod_finish(&c);
}

FactorizationStatus SparseCholesky::factorize(const double* values) {
  cholmod_sparse& A = impl_->matrix;
  A.x = const_cast<double*>(values);
  A.xtype = CHOLMOD_REAL;
  cholmod_common& c = impl_->common;
  const int ok = cholmod_factorize(&A, impl_->factor, &c);
  A.xtype = CHOLMOD_PATTERN;
  A.x = nullptr;
  if (!ok || c.status < CHOLMOD_OK) return FactorizationStatus::kFailure;
  if (c.status == CHOLMOD_NOT_POSDEF || impl_->factor->minor < impl_->factor->n) {
    return FactorizationStatus::kNotPositiveDefinite;
  }
  const cholmod_factor* L = impl_->factor;
  if (!L->is_ll) {
    // Keep D^{-1/2} for the symmetric solves; a non-positive pivot means A is indefinite,
    // which only the Sturm count (negative_pivots) may use.
    const int* p = static_cast<const int*>(L->p);
    const double* values = static_cast<const double*>(L->x);
    impl_->inverse_sqrt_pivots.resize(L->n);
    for (size_t j = 0; j < L->n; ++j) {
      const double d = values[p[j]];
      impl_->inverse_sqrt_pivots[j] = d > 0.0 ? 1.0 / std::sqrt(d) : 0.0;
    }
  }
  return FactorizationStatus::kSuccess;
}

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

}  // namespace

void SparseCholesky::solve_lower(const double* b, double* x) {
  cholmod_dense B = view_dense(b, pattern_.size, 1);
  const int ok = cholmod_solve2(CHOLMOD_L, impl_->factor, &B, nullptr, &impl_->x, nullptr, &impl_->y, &impl_->e,
                                &impl_->common);
  assert(ok);
  (void)ok;
  const double* solved = static_cast<const double*>(impl_->x->x);
  if (impl_->factor->is_ll) {
    std::memcpy(x, solved, sizeof(double) * B.nzmax);
  } else {
    for (int i = 0; i < pattern_.size; ++i) x[i] = solved[i] * impl_->inverse_sqrt_pivots[static_cast<size_t>(i)];
  }
}

void SparseCholesky::solve_upper(const double* b, double* x) {
  if (!impl_->factor->is_ll) {
    impl_->scaled.resize(static_cast<size_t>(pattern_.size));
    for (int i = 0; i < pattern_.size; ++i) {
      impl_->scaled[static_cast<size_t>(i)] = b[i] * impl_->inverse_sqrt_pivots[static_cast<size_t>(i)];
    }
    b = impl_->scaled.data();
  }
  cholmod_dense B = view_dense(b, pattern_.size, 1);
  const int ok = cholmod_solve2(CHOLMOD_Lt, impl_->factor, &B, nullptr, &impl_->x, nullptr, &impl_->y, &impl_->e,
                                &impl_->common);
  assert(ok);
  (void)ok;
  std::memcpy(x, impl_->x->x, sizeof(double) * B.nzmax);
}

std::vector<int> SparseCholesky::permutation() const {
  const int* perm = static_cast<const int*>(impl_->factor->Perm);
  return std::vector<int>(perm, perm + impl_->factor->n);
}

void SparseCholesky::solve(const double* b, double* x, int columns) {
  cholmod_dense B = view_dense(b, pattern_.size, columns);
  const int ok = cholmod_solve2(CHOLMOD_A, impl_->factor, &B, nullptr, &impl_->x, nullptr, &impl_->y, &impl_->e,
                                &impl_->common);
  assert(ok && "cholmod_solve2 failed on a successful factorization");
  (void)ok;
  std::memcpy(x, impl_->x->x, sizeof(double) * B.nzmax);
}

int SparseCholesky::negative_pivots() const {
  const cholmod_factor* L = impl_->factor;
  assert(!L->is_ll && !L->is_super && "negative_pivots needs a simplicial LDL^T factor");
  const int* p = static_cast<const int*>(L->p);
  const double* values = static_cast<const double*>(L->x);
  int count = 0;
  for (size_t j = 0; j < L->n; ++j) {
    if (values[p[j]] < 0.0) ++count;
  }
  return count;
}

long SparseCholesky::factor_nonzeros() const {
  const cholmod_factor* L = impl_->factor;
  if (L->is_super) {
    long total = 0;
    const int* super = static_cast<const int*>(L->super);
    const int* pi = static_cast<const int*>(L->pi);
    for (size_t s = 0; s < L->nsuper; ++s) {
      const long cols = super[s + 1] - super[s];
      const long rows = pi[s + 1] - pi[s];
      total += cols * rows - cols * (cols - 1) / 2;
    }
    return total;
  }
  const int* colcount = static_cast<const int*>(L->ColCount);
  long total = 0;
  for (size_t j = 0; j < L->n; ++j) total += colcount[j];
  return total;
}

bool SparseCholesky::is_supernodal() const { return impl_->factor->is_super != 0; }

}  // namespace evovox::fem
