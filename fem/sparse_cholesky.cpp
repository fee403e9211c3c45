#include "evovox/fem/sparse_cholesky.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>
#include <cstring>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cholmod.h>

// OpenBLAS's own thread pool would compete with evovox's one-model-per-thread parallelism and
// make timings depend on the machine's load; the symbol exists only when OpenBLAS backs BLAS.
extern "C" void openblas_set_num_threads(int) __attribute__((weak));

namespace evovox::fem {

namespace {

// The supernodal structure of a CHOLMOD factor, typed: supernode s owns columns
// first_column[s] .. first_column[s+1]-1 and rows rows[row_start[s] .. row_start[s+1]-1] (its own
// columns first), its values a column-major block at value_start[s].
struct Supernodes {
  explicit Supernodes(const cholmod_factor& f)
      : count(static_cast<int>(f.nsuper)),
        first_column(static_cast<const int*>(f.super)),
        row_start(static_cast<const int*>(f.pi)),
        value_start(static_cast<const int*>(f.px)),
        rows(static_cast<const int*>(f.s)) {}
  int count;
  const int* first_column;
  const int* row_start;
  const int* value_start;
  const int* rows;
};

}  // namespace

struct SparseCholesky::Impl {
  cholmod_common common{};
  cholmod_sparse matrix{};
  cholmod_factor* factor = nullptr;
  cholmod_dense* x = nullptr;  // reused solve workspaces, owned by CHOLMOD
  cholmod_dense* y = nullptr;
  cholmod_dense* e = nullptr;
  std::vector<double> inverse_sqrt_pivots;  // D^{-1/2} of an LDL^T factor
  std::vector<double> scaled;                // scratch for solve_upper

  // kSupernodalEigenBlocks: where each stored entry of A lands in L->x, which supernode owns
  // each column, and workspaces of the left-looking factorization.
  bool own_numeric = false;
  std::vector<int> destination;
  std::vector<int> supernode_of_column;
  std::vector<int> local_row;  // global row -> row within the current supernode
  std::vector<int> head, next, row_position;
  std::vector<double> update;

  std::vector<double> gathered;  // one supernode's rows, for the solves
  std::vector<double> inverted;  // P of every supernode, laid out like L->x

  void prepare_own_numeric(const CscPattern& pattern);
  FactorizationStatus own_numeric_factorize(const double* values);
  void own_solve_lower(double* x);
  void own_solve_upper(double* x);
};

// Supernodal triangular solves on the factor above. After each factorization every supernode
// S = [L11; L21] is also kept inverted as P = [L11^{-1}; L21 L11^{-1}], which turns both solves
// into one dense matrix-vector product per supernode: Eigen's triangular solves are slow on
// the small diagonal blocks of 2-D meshes, and a modal solve applies the factor ~40 times.
//   forward  (x = L^{-1} b):  [x_s; t] = P x_s,        then x_below -= t
//   backward (x = L^{-T} b):  x_s = P^T [x_s; -x_below]
// A supernode's columns are consecutive, so x_s is a contiguous slice.
void SparseCholesky::Impl::own_solve_lower(double* x) {
  using Block = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  const Supernodes sn_view(*factor);
  const int nsuper = sn_view.count;
  const int* super = sn_view.first_column;
  const int* pi = sn_view.row_start;
  const int* px = sn_view.value_start;
  const int* Ls = sn_view.rows;
  for (int sn = 0; sn < nsuper; ++sn) {
    const int k1 = super[sn], columns = super[sn + 1] - k1;
    const int rows = pi[sn + 1] - pi[sn];
    const Block P(inverted.data() + px[sn], rows, columns, Eigen::OuterStride<>(rows));
    Eigen::Map<Eigen::VectorXd> xs(x + k1, columns);
    Eigen::Map<Eigen::VectorXd> t(gathered.data(), rows);
    t.noalias() = P * xs;
    xs = t.head(columns);
    const int* r = Ls + pi[sn];
    for (int q = columns; q < rows; ++q) x[r[q]] -= t[q];
  }
}

void SparseCholesky::Impl::own_solve_upper(double* x) {
  using Block = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  const Supernodes sn_view(*factor);
  const int nsuper = sn_view.count;
  const int* super = sn_view.first_column;
  const int* pi = sn_view.row_start;
  const int* px = sn_view.value_start;
  const int* Ls = sn_view.rows;
  for (int sn = nsuper - 1; sn >= 0; --sn) {
    const int k1 = super[sn], columns = super[sn + 1] - k1;
    const int rows = pi[sn + 1] - pi[sn];
    const Block P(inverted.data() + px[sn], rows, columns, Eigen::OuterStride<>(rows));
    Eigen::Map<Eigen::VectorXd> xs(x + k1, columns);
    Eigen::Map<Eigen::VectorXd> t(gathered.data(), rows);
    const int* r = Ls + pi[sn];
    t.head(columns) = xs;
    for (int q = columns; q < rows; ++q) t[q] = -x[r[q]];
    xs.noalias() = P.transpose() * t;
  }
}

void SparseCholesky::Impl::prepare_own_numeric(const CscPattern& pattern) {
  const int n = pattern.size;
  const int nnz = pattern.column_starts[n];
  // One throw-away factorization of a diagonal matrix makes CHOLMOD allocate the supernodal
  // numeric storage whose layout the kernel below fills.
  std::vector<double> identity(static_cast<size_t>(nnz), 0.0);
  for (int j = 0; j < n; ++j) identity[static_cast<size_t>(pattern.column_starts[j + 1] - 1)] = 1.0;
  matrix.x = identity.data();
  matrix.xtype = CHOLMOD_REAL;
  cholmod_factorize(&matrix, factor, &common);
  matrix.xtype = CHOLMOD_PATTERN;
  matrix.x = nullptr;
  if (common.status < CHOLMOD_OK || !factor->is_super) {
    throw std::runtime_error("CHOLMOD did not produce a supernodal factor");
  }
  const Supernodes sn_view(*factor);
  const int nsuper = sn_view.count;
  const int* super = sn_view.first_column;
  const int* pi = sn_view.row_start;
  const int* px = sn_view.value_start;
  const int* Ls = sn_view.rows;
  supernode_of_column.resize(static_cast<size_t>(n));
  size_t largest_update = 0;
  for (int sn = 0; sn < nsuper; ++sn) {
    for (int k = super[sn]; k < super[sn + 1]; ++k) supernode_of_column[static_cast<size_t>(k)] = sn;
    const size_t rows = static_cast<size_t>(pi[sn + 1] - pi[sn]);
    largest_update = std::max(largest_update, rows * rows);
  }
  update.resize(largest_update);
  gathered.resize(static_cast<size_t>(std::sqrt(static_cast<double>(largest_update))) + 1);
  inverted.resize(factor->xsize);
  // Entry (i, j), i <= j, of the upper triangle is L's lower entry (j, i): column i, row j.
  destination.resize(static_cast<size_t>(nnz));
  for (int j = 0; j < n; ++j) {
    for (int p = pattern.column_starts[j]; p < pattern.column_starts[j + 1]; ++p) {
      const int i = pattern.row_indices[p];
      const int sn = supernode_of_column[static_cast<size_t>(i)];
      const int* rows_begin = Ls + pi[sn];
      const int* rows_end = Ls + pi[sn + 1];
      const int* found = std::lower_bound(rows_begin, rows_end, j);
      assert(found != rows_end && *found == j && "A's pattern must lie inside L's");
      const int rows = static_cast<int>(rows_end - rows_begin);
      destination[static_cast<size_t>(p)] = px[sn] + (i - super[sn]) * rows + static_cast<int>(found - rows_begin);
    }
  }
  local_row.assign(static_cast<size_t>(n), -1);
  head.assign(static_cast<size_t>(nsuper), -1);
  next.assign(static_cast<size_t>(nsuper), -1);
  row_position.assign(static_cast<size_t>(nsuper), 0);
  own_numeric = true;
}

// Left-looking supernodal Cholesky (as in CHOLMOD's own), writing into CHOLMOD's factor so that
// its solves apply unchanged. Each supernode gathers the updates of the earlier supernodes that
// have rows in its columns (kept in linked lists), then factors its diagonal block and solves
// for the rows below it.
FactorizationStatus SparseCholesky::Impl::own_numeric_factorize(const double* values) {
  using Block = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  const Supernodes sn_view(*factor);
  const int nsuper = sn_view.count;
  const int* super = sn_view.first_column;
  const int* pi = sn_view.row_start;
  const int* px = sn_view.value_start;
  const int* Ls = sn_view.rows;
  double* Lx = static_cast<double*>(factor->x);
  std::fill(Lx, Lx + factor->xsize, 0.0);
  for (size_t p = 0; p < destination.size(); ++p) Lx[destination[p]] = values[p];
  std::fill(head.begin(), head.end(), -1);

  for (int sn = 0; sn < nsuper; ++sn) {
    const int k1 = super[sn], k2 = super[sn + 1];
    const int columns = k2 - k1;
    const int first_row = pi[sn];
    const int rows = pi[sn + 1] - first_row;
    Block S(Lx + px[sn], rows, columns, Eigen::OuterStride<>(rows));
    for (int q = 0; q < rows; ++q) local_row[static_cast<size_t>(Ls[first_row + q])] = q;

    for (int d = head[static_cast<size_t>(sn)]; d != -1;) {
      const int following = next[static_cast<size_t>(d)];
      const int d_first = pi[d], d_end = pi[d + 1];
      const int d_rows = d_end - d_first;
      const int d_columns = super[d + 1] - super[d];
      const int p1 = row_position[static_cast<size_t>(d)];
      int p2 = p1;
      while (p2 < d_end && Ls[p2] < k2) ++p2;
      const int inside = p2 - p1;     // d's rows that are columns of sn
      const int below = d_end - p1;  // d's rows from k1 on
      const Block D(Lx + px[d], d_rows, d_columns, Eigen::OuterStride<>(d_rows));
      Eigen::Map<Eigen::MatrixXd> C(update.data(), below, inside);
      C.noalias() = D.middleRows(p1 - d_first, below) * D.middleRows(p1 - d_first, inside).transpose();
      for (int jj = 0; jj < inside; ++jj) {
        const int column = Ls[p1 + jj] - k1;
        for (int ii = jj; ii < below; ++ii) S(local_row[static_cast<size_t>(Ls[p1 + ii])], column) -= C(ii, jj);
      }
      row_position[static_cast<size_t>(d)] = p2;
      if (p2 < d_end) {
        const int target = supernode_of_column[static_cast<size_t>(Ls[p2])];
        next[static_cast<size_t>(d)] = head[static_cast<size_t>(target)];
        head[static_cast<size_t>(target)] = d;
      }
      d = following;
    }

    Eigen::Ref<Eigen::MatrixXd, 0, Eigen::OuterStride<>> diagonal = S.topRows(columns);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd, 0, Eigen::OuterStride<>>> llt(diagonal);
    if (llt.info() != Eigen::Success) return FactorizationStatus::kNotPositiveDefinite;
    Block P(inverted.data() + px[sn], rows, columns, Eigen::OuterStride<>(rows));
    P.topRows(columns).setIdentity();
    diagonal.triangularView<Eigen::Lower>().solveInPlace(P.topRows(columns));
    if (rows > columns) {
      auto off_diagonal = S.bottomRows(rows - columns);
      diagonal.triangularView<Eigen::Lower>().transpose().solveInPlace<Eigen::OnTheRight>(off_diagonal);
      P.bottomRows(rows - columns).noalias() =
          off_diagonal * P.topRows(columns).triangularView<Eigen::Lower>();
      row_position[static_cast<size_t>(sn)] = first_row + columns;
      const int target = supernode_of_column[static_cast<size_t>(Ls[first_row + columns])];
      next[static_cast<size_t>(sn)] = head[static_cast<size_t>(target)];
      head[static_cast<size_t>(target)] = sn;
    }
  }
  return FactorizationStatus::kSuccess;
}

SparseCholesky::SparseCholesky(const CscPattern& pattern, const Options& options)
    : pattern_(pattern), impl_(std::make_unique<Impl>()) {
  if (openblas_set_num_threads != nullptr) openblas_set_num_threads(1);
  cholmod_common& c = impl_->common;
  cholmod_start(&c);
  c.print = 0;
  c.error_handler = nullptr;  // failures come back as status codes
  switch (options.method) {
    case Options::Method::kAuto: c.supernodal = CHOLMOD_AUTO; break;
    case Options::Method::kSimplicial: c.supernodal = CHOLMOD_SIMPLICIAL; break;
    case Options::Method::kSupernodal: c.supernodal = CHOLMOD_SUPERNODAL; break;
    case Options::Method::kSupernodalEigenBlocks: c.supernodal = CHOLMOD_SUPERNODAL; break;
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
  if (options.ordering == Options::Ordering::kNatural) {
    const int* perm = static_cast<const int*>(impl_->factor->Perm);
    for (int k = 0; k < pattern.size; ++k) {
      if (perm[k] != k) throw std::logic_error("CHOLMOD reordered a pattern analysed with natural ordering");
    }
  }
  if (options.method == Options::Method::kSupernodalEigenBlocks) {
    // The kernel scatters A without permuting it: the caller orders the pattern beforehand.
    if (options.ordering != Options::Ordering::kNatural || options.ldlt) {
      throw std::invalid_argument("kSupernodalEigenBlocks needs Ordering::kNatural and LL^T");
    }
    impl_->prepare_own_numeric(pattern);
  }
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
  if (impl_->own_numeric) return impl_->own_numeric_factorize(values);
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
  if (impl_->own_numeric) {
    std::memcpy(x, b, sizeof(double) * static_cast<size_t>(pattern_.size));
    impl_->own_solve_lower(x);
    return;
  }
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
  if (impl_->own_numeric) {
    std::memcpy(x, b, sizeof(double) * static_cast<size_t>(pattern_.size));
    impl_->own_solve_upper(x);
    return;
  }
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
  if (impl_->own_numeric) {
    // Column by column on the inverted supernodes: keeps BLAS (and its thread pool) out of the
    // hot path, which measured faster than CHOLMOD's supernodal multi-column solve here.
    const size_t n = static_cast<size_t>(pattern_.size);
    std::memcpy(x, b, sizeof(double) * n * static_cast<size_t>(columns));
    for (int c = 0; c < columns; ++c) {
      impl_->own_solve_lower(x + n * static_cast<size_t>(c));
      impl_->own_solve_upper(x + n * static_cast<size_t>(c));
    }
    return;
  }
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
