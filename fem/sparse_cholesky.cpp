#include "evovox/fem/sparse_cholesky.h"

#include <cassert>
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
  c.method[0].ordering = CHOLMOD_AMD;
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
  return FactorizationStatus::kSuccess;
}

void SparseCholesky::solve(const double* b, double* x, int columns) {
  cholmod_dense B{};
  B.nrow = static_cast<size_t>(pattern_.size);
  B.ncol = static_cast<size_t>(columns);
  B.nzmax = B.nrow * B.ncol;
  B.d = B.nrow;
  B.x = const_cast<double*>(b);
  B.xtype = CHOLMOD_REAL;
  B.dtype = CHOLMOD_DOUBLE;
  cholmod_common& c = impl_->common;
  const int ok = cholmod_solve2(CHOLMOD_A, impl_->factor, &B, nullptr, &impl_->x, nullptr, &impl_->y, &impl_->e, &c);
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
