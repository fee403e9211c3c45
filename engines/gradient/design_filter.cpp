#include "evovox/gradient/design_filter.h"

#include <cmath>
#include <unordered_map>

namespace evovox::gradient {

DesignFilter::DesignFilter(const core::DesignSpace& space, double radius_voxels) {
  const std::size_t n = space.voxels.size();
  std::unordered_map<std::size_t, std::size_t> variable_of;
  for (std::size_t v = 0; v < n; ++v) variable_of[space.voxels[v]] = v;
  const GridSize& g = space.grid;
  const int reach = radius_voxels > 1.0 ? static_cast<int>(std::ceil(radius_voxels)) - 1 : 0;
  row_start_.push_back(0);
  for (std::size_t v = 0; v < n; ++v) {
    const std::size_t index = space.voxels[v];
    const int x = static_cast<int>(index % static_cast<std::size_t>(g.nx));
    const int y = static_cast<int>((index / static_cast<std::size_t>(g.nx)) % static_cast<std::size_t>(g.ny));
    const int z = static_cast<int>(index / (static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny)));
    const std::size_t begin = column_.size();
    double total = 0.0;
    for (int dz = -reach; dz <= reach; ++dz) {
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          const int nx = x + dx, ny = y + dy, nz = z + dz;
          if (nx < 0 || ny < 0 || nz < 0 || nx >= g.nx || ny >= g.ny || nz >= g.nz) continue;
          const double w = reach == 0 ? 1.0 : radius_voxels - std::sqrt(double(dx * dx + dy * dy + dz * dz));
          if (w <= 0.0) continue;
          const std::size_t neighbour = static_cast<std::size_t>(nx) +
                                        static_cast<std::size_t>(g.nx) *
                                            (static_cast<std::size_t>(ny) + static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(nz));
          const auto it = variable_of.find(neighbour);
          if (it == variable_of.end()) continue;  // outside the envelope
          column_.push_back(it->second);
          weight_.push_back(w);
          total += w;
        }
      }
    }
    for (std::size_t k = begin; k < column_.size(); ++k) weight_[k] /= total;
    row_start_.push_back(column_.size());
  }
}

std::vector<double> DesignFilter::apply(std::span<const double> x) const {
  std::vector<double> out(size(), 0.0);
  for (std::size_t r = 0; r < size(); ++r) {
    for (std::size_t k = row_start_[r]; k < row_start_[r + 1]; ++k) out[r] += weight_[k] * x[column_[k]];
  }
  return out;
}

std::vector<double> DesignFilter::apply_transpose(std::span<const double> gradient) const {
  std::vector<double> out(size(), 0.0);
  for (std::size_t r = 0; r < size(); ++r) {
    for (std::size_t k = row_start_[r]; k < row_start_[r + 1]; ++k) out[column_[k]] += weight_[k] * gradient[r];
  }
  return out;
}

}  // namespace evovox::gradient
