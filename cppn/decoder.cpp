#include "evovox/cppn/decoder.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "evovox/materials/input_error.h"

namespace evovox::cppn {

void DecoderSpec::validate() const {
  const std::size_t n = materials.size();
  switch (kind) {
    case DecoderKind::kStiffOrSoft:
      if (n != 2) throw InputError("decoder stiff-or-soft needs exactly 2 materials (soft, stiff)");
      break;
    case DecoderKind::kOrderedMaterials:
    case DecoderKind::kPresenceArgmax:
      if (n < 1) throw InputError("decoder needs at least one material");
      break;
    case DecoderKind::kHierarchical:
      if (n != 3) throw InputError("decoder hierarchical needs exactly 3 materials (tissue, muscle A, muscle B)");
      break;
    case DecoderKind::kPresenceBinary:
      if (n != 2) throw InputError("decoder presence-binary needs exactly 2 materials (tissue, muscle)");
      break;
    case DecoderKind::kTwoTraits:
      if (n != 4) {
        throw InputError("decoder two-traits needs exactly 4 materials (neither trait, the first, the second, both)");
      }
      break;
  }
  for (MaterialIndex m : materials) {
    if (m == kEmptyVoxel) throw InputError("decoder materials must not include the empty index 0");
  }
}

int DecoderSpec::outputs_needed() const {
  switch (kind) {
    case DecoderKind::kStiffOrSoft: return 1;
    case DecoderKind::kOrderedMaterials: return 1;
    case DecoderKind::kPresenceArgmax: return 1 + static_cast<int>(materials.size());
    case DecoderKind::kHierarchical: return 3;
    case DecoderKind::kTwoTraits: return 3;
    case DecoderKind::kPresenceBinary: return 2;
  }
  return 1;
}

VoxelLayout decode(const DecoderSpec& spec, const Eigen::ArrayXXd& outputs, const GridSize& grid, double voxel_size_m) {
  assert(outputs.rows() == static_cast<Eigen::Index>(grid.count()));
  assert(outputs.cols() >= spec.outputs_needed());
  VoxelLayout layout(grid, voxel_size_m, kEmptyVoxel);
  auto& cells = layout.materials();
  const bool fixed_shape = spec.envelope.has_value();
  const int n = static_cast<int>(spec.materials.size());
  for (Eigen::Index v = 0; v < outputs.rows(); ++v) {
    const std::size_t i = static_cast<std::size_t>(v);
    if (fixed_shape && spec.envelope->materials()[i] == kEmptyVoxel) continue;
    MaterialIndex m = kEmptyVoxel;
    switch (spec.kind) {
      case DecoderKind::kStiffOrSoft:
        m = outputs(v, 0) > 0.0 ? spec.materials[1] : spec.materials[0];
        break;
      case DecoderKind::kOrderedMaterials: {
        const int bin = std::clamp(static_cast<int>(std::floor((outputs(v, 0) + 1.0) * 0.5 * n)), 0, n - 1);
        m = spec.materials[static_cast<std::size_t>(bin)];
        break;
      }
      case DecoderKind::kPresenceArgmax: {
        if (!fixed_shape && outputs(v, 0) <= 0.0) break;
        Eigen::Index best = 0;
        outputs.row(v).segment(1, n).maxCoeff(&best);
        m = spec.materials[static_cast<std::size_t>(best)];
        break;
      }
      case DecoderKind::kHierarchical:
        if (!fixed_shape && outputs(v, 0) <= 0.0) break;
        if (outputs(v, 1) <= 0.0) {
          m = spec.materials[0];
        } else {
          m = outputs(v, 2) > 0.0 ? spec.materials[1] : spec.materials[2];
        }
        break;
      case DecoderKind::kPresenceBinary:
        if (!fixed_shape && outputs(v, 0) <= 0.0) break;
        m = spec.materials[outputs(v, 1) > 0.0 ? 1 : 0];
        break;
      case DecoderKind::kTwoTraits:
        if (!fixed_shape && outputs(v, 0) <= 0.0) break;
        m = spec.materials[static_cast<std::size_t>((outputs(v, 1) > 0.0 ? 1 : 0) + (outputs(v, 2) > 0.0 ? 2 : 0))];
        break;
    }
    cells[i] = m;
  }
  return layout;
}

}  // namespace evovox::cppn
