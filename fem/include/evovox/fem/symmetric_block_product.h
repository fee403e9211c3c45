#pragma once
// Y = A X for a symmetric sparse A stored as its upper triangle (compressed columns, the
// diagonal the last entry of every column) and a block X of a few vectors stored row-major.
//
// Why not Eigen's selfAdjointView product: that walks the sparse matrix once per column of X;
// this kernel walks it once for the whole block, updating short fixed-width rows, which
// measured 3x faster for the 11-vector residual block of the 40x10 beam (bench_modal,
// BM_SymmetricBlockProduct).

#include <Eigen/Core>

namespace evovox::fem {

// `x` must have rows == size; `y` is resized to x's shape. Any column count works; counts up
// to 16 run through fixed-width kernels on a row-major copy padded to a multiple of 4 columns.
void symmetric_block_product(int size, const int* column_starts, const int* row_indices, const double* values,
                             const Eigen::MatrixXd& x, Eigen::MatrixXd& y);

}  // namespace evovox::fem
