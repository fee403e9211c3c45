#pragma once
// Continuous materials for gradient-based design: each voxel a blend between two library
// materials, `from` at fraction 0 and `to` at fraction 1 (the soft and the stiff material of a
// two-material library, or neighbours in stiffness of an ordered one).
//
// The interpolation rule (SIMP for stiffness, linear for mass), per element:
//   K_e(x) = (1 - x^p) K_from + x^p K_to,   M_e(x) = (1 - x) M_from + x M_to.
// With equal Poisson ratios this is E(x) = E_from + x^p (E_to - E_from) and
// rho(x) = rho_from + x (rho_to - rho_from); with different ones it interpolates the element
// matrices the same way. At x = 0 and x = 1 it is exactly the discrete material.

#include <string>
#include <vector>

#include "evovox/materials/grading.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::fem {

struct MaterialBlend {
  // One entry per voxel of the grid (VoxelLayout order); voxels outside the envelope are
  // ignored. Indices are 1-based library materials.
  std::vector<MaterialIndex> from;
  std::vector<MaterialIndex> to;
  std::vector<double> fraction;  // in [0, 1]
  // The SIMP exponent p of the stiffness rule (>= 1); 3 is the usual choice in topology
  // optimization, 1 interpolates linearly.
  double penalty = 3.0;

  // A blend between two materials for every voxel of `grid`, all at `fraction`.
  static MaterialBlend uniform(GridSize grid, MaterialIndex from, MaterialIndex to, double fraction, double penalty = 3.0);

  // A graded layout (materials/grading.h) as the gradient methods' continuous optimum reads it:
  // each voxel from its own material towards `grading.to`, linearly (penalty 1). Voxels outside
  // the envelope get material 1 at fraction 0 (ignored by the solve).
  static MaterialBlend graded(const VoxelLayout& layout, const Grading& grading);

  // Sizes, indices (1..library_size) and ranges; the message names the voxel.
  bool IsValid(std::size_t voxel_count, std::size_t library_size, std::string* error) const;
};

}  // namespace evovox::fem
