#include "evovox/fem/symmetric_block_product.h"

#include <cassert>

#include <Eigen/SparseCore>

namespace evovox::fem {

namespace {

// Width is the padded column count of px/py (row-major, leading dimension Width).
template <int Width>
void product_fixed(int n, const int* starts, const int* rows, const double* values, const double* px, double* py) {
  using Row = Eigen::Matrix<double, 1, Width>;
  for (int j = 0; j < n; ++j) {
    const Eigen::Map<const Row> xj(px + static_cast<Eigen::Index>(j) * Width);
    Row accumulated = Row::Zero();
    const int diagonal = starts[j + 1] - 1;
    assert(rows[diagonal] == j);
    for (int p = starts[j]; p < diagonal; ++p) {
      const Eigen::Index i = rows[p];
      const double a = values[p];
      accumulated.noalias() += a * Eigen::Map<const Row>(px + i * Width);
      Eigen::Map<Row>(py + i * Width).noalias() += a * xj;
    }
    Eigen::Map<Row>(py + static_cast<Eigen::Index>(j) * Width).noalias() += accumulated + values[diagonal] * xj;
  }
}

}  // namespace

void symmetric_block_product(int size, const int* column_starts, const int* row_indices, const double* values,
                             const Eigen::MatrixXd& x, Eigen::MatrixXd& y) {
  assert(x.rows() == size);
  const Eigen::Index columns = x.cols();
  const Eigen::Index width = (columns + 3) / 4 * 4;
  if (width == 0 || width > 16) {
    // Wide blocks are rare (many requested modes); Eigen's product is fine there.
    const Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int>> a(size, size, column_starts[size],
                                                                                 column_starts, row_indices, values);
    y.noalias() = a.selfadjointView<Eigen::Upper>() * x;
    return;
  }
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor padded_x = RowMajor::Zero(size, width);
  padded_x.leftCols(columns) = x;
  RowMajor padded_y = RowMajor::Zero(size, width);
  switch (width) {
    case 4: product_fixed<4>(size, column_starts, row_indices, values, padded_x.data(), padded_y.data()); break;
    case 8: product_fixed<8>(size, column_starts, row_indices, values, padded_x.data(), padded_y.data()); break;
    case 12: product_fixed<12>(size, column_starts, row_indices, values, padded_x.data(), padded_y.data()); break;
    default: product_fixed<16>(size, column_starts, row_indices, values, padded_x.data(), padded_y.data()); break;
  }
  y = padded_y.leftCols(columns);
}

}  // namespace evovox::fem
