#include "evovox/fem/blend.h"

#include <cassert>
#include <cmath>

namespace evovox::fem {

MaterialBlend MaterialBlend::uniform(GridSize grid, MaterialIndex from, MaterialIndex to, double fraction, double penalty) {
  MaterialBlend blend;
  blend.from.assign(grid.count(), from);
  blend.to.assign(grid.count(), to);
  blend.fraction.assign(grid.count(), fraction);
  blend.penalty = penalty;
  return blend;
}

MaterialBlend MaterialBlend::graded(const VoxelLayout& layout, const Grading& grading) {
  assert(grading.fractions.size() == layout.materials().size() && "a grading has one fraction per grid voxel");
  MaterialBlend blend;
  blend.penalty = 1.0;
  blend.from.assign(layout.materials().begin(), layout.materials().end());
  blend.to.assign(blend.from.size(), grading.to);
  blend.fraction = grading.fractions;
  for (std::size_t v = 0; v < blend.from.size(); ++v) {
    if (blend.from[v] != kEmptyVoxel) continue;
    blend.from[v] = blend.to[v] = 1;
    blend.fraction[v] = 0.0;
  }
  return blend;
}

bool MaterialBlend::IsValid(std::size_t voxel_count, std::size_t library_size, std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (from.size() != voxel_count || to.size() != voxel_count || fraction.size() != voxel_count) {
    return fail("material blend: from, to and fraction need one entry per voxel of the grid (" +
                std::to_string(voxel_count) + ")");
  }
  if (!(penalty >= 1.0) || !std::isfinite(penalty)) return fail("material blend: penalty must be >= 1");
  for (std::size_t v = 0; v < voxel_count; ++v) {
    if (from[v] < 1 || from[v] > library_size || to[v] < 1 || to[v] > library_size) {
      return fail("material blend: voxel " + std::to_string(v) + " blends materials " + std::to_string(from[v]) +
                  " and " + std::to_string(to[v]) + ", allowed 1.." + std::to_string(library_size));
    }
    if (!(fraction[v] >= 0.0 && fraction[v] <= 1.0)) {
      return fail("material blend: voxel " + std::to_string(v) + " has fraction " + std::to_string(fraction[v]) +
                  ", allowed [0, 1]");
    }
  }
  return true;
}

}  // namespace evovox::fem
