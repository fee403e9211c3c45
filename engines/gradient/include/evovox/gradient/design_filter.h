#pragma once
// The density filter of topology optimization: each design variable becomes the weighted mean
// of the variables within `radius_voxels` of it (cone weights max(0, r - distance), distances
// between voxel centres in voxel edges), over design voxels only. It removes checkerboards and
// features smaller than the radius, and makes the gradient smooth. A radius of 1 or less is the
// identity. Linear: apply() and its transpose for the chain rule.

#include <span>
#include <vector>

#include "evovox/core/differentiable_task.h"

namespace evovox::gradient {

class DesignFilter {
 public:
  DesignFilter(const core::DesignSpace& space, double radius_voxels);

  std::vector<double> apply(std::span<const double> x) const;
  // The transpose: d loss / d x from d loss / d (filtered x).
  std::vector<double> apply_transpose(std::span<const double> gradient) const;
  std::size_t size() const { return row_start_.size() - 1; }

 private:
  // Row-normalised weights, compressed rows.
  std::vector<std::size_t> row_start_;
  std::vector<std::size_t> column_;
  std::vector<double> weight_;
};

}  // namespace evovox::gradient
