// evovox's implementation of Factorization: CHOLMOD's supernodal analysis, then a left-looking
// supernodal numeric factorization and triangular solves on Eigen dense blocks.

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "cholmod_analysis.h"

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

FactorizationOptions natural_ll() {
  FactorizationOptions o;
  o.method = FactorizationOptions::Method::kSupernodal;
  o.ordering = FactorizationOptions::Ordering::kNatural;
  return o;
}

class SupernodalEigenBlocks final : public Factorization {
 public:
  explicit SupernodalEigenBlocks(const CscPattern& pattern);
  FactorizationStatus factorize(const double* values) override;
  void solve(const double* b, double* x, int columns) override {
    // Column by column on the inverted supernodes: keeps BLAS (and its thread pool) out of the
    // hot path, which measured faster than CHOLMOD's supernodal multi-column solve here.
    const size_t n = static_cast<size_t>(size());
    std::memcpy(x, b, sizeof(double) * n * static_cast<size_t>(columns));
    for (int c = 0; c < columns; ++c) {
      forward(x + n * static_cast<size_t>(c));
      backward(x + n * static_cast<size_t>(c));
    }
  }
  void solve_lower(const double* b, double* x) override {
    std::memcpy(x, b, sizeof(double) * static_cast<size_t>(size()));
    forward(x);
  }
  void solve_upper(const double* b, double* x) override {
    std::memcpy(x, b, sizeof(double) * static_cast<size_t>(size()));
    backward(x);
  }
  int negative_pivots() const override {
    assert(false && "negative_pivots needs a simplicial LDL^T factor");
    return 0;
  }
  long factor_nonzeros() const override { return analysis_.factor_nonzeros(); }
  int size() const override { return analysis_.pattern.size; }

 private:
  void forward(double* x);
  void backward(double* x);

  CholmodAnalysis analysis_;
  // Where each stored entry of A lands in L->x, which supernode owns each column, and
  // workspaces of the left-looking factorization.
  std::vector<int> destination;
  std::vector<int> supernode_of_column;
  std::vector<int> local_row;  // global row -> row within the current supernode
  std::vector<int> head, next, row_position;
  std::vector<double> update;
  std::vector<double> gathered;  // one supernode's rows, for the solves
  std::vector<double> inverted;  // P of every supernode, laid out like L->x
};

// Supernodal triangular solves on the factor above. After each factorization every supernode
// S = [L11; L21] is also kept inverted as P = [L11^{-1}; L21 L11^{-1}], which turns both solves
// into one dense matrix-vector product per supernode: Eigen's triangular solves are slow on
// the small diagonal blocks of 2-D meshes, and a modal solve applies the factor ~40 times.
//   forward  (x = L^{-1} b):  [x_s; t] = P x_s,        then x_below -= t
//   backward (x = L^{-T} b):  x_s = P^T [x_s; -x_below]
// A supernode's columns are consecutive, so x_s is a contiguous slice.
void SupernodalEigenBlocks::forward(double* x) {
  using Block = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  const Supernodes sn_view(*analysis_.factor);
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

void SupernodalEigenBlocks::backward(double* x) {
  using Block = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  const Supernodes sn_view(*analysis_.factor);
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

SupernodalEigenBlocks::SupernodalEigenBlocks(const CscPattern& pattern_in)
    : analysis_(pattern_in, natural_ll()) {
  const CscPattern& pattern = analysis_.pattern;
  cholmod_sparse& matrix = analysis_.matrix;
  cholmod_factor* factor = analysis_.factor;
  cholmod_common& common = analysis_.common;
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
}

// Left-looking supernodal Cholesky (as in CHOLMOD's own), writing into CHOLMOD's factor so that
// its solves apply unchanged. Each supernode gathers the updates of the earlier supernodes that
// have rows in its columns (kept in linked lists), then factors its diagonal block and solves
// for the rows below it.
FactorizationStatus SupernodalEigenBlocks::factorize(const double* values) {
  cholmod_factor* factor = analysis_.factor;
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

}  // namespace

std::unique_ptr<Factorization> make_supernodal_eigen_blocks(const CscPattern& pattern) {
  return std::make_unique<SupernodalEigenBlocks>(pattern);
}

}  // namespace evovox::fem
