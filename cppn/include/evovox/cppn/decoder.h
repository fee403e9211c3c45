#pragma once
// From CPPN outputs (one row per voxel) to a voxel layout.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "evovox/materials/voxel_layout.h"

namespace evovox::cppn {

enum class DecoderKind {
  // (a) chapter 7: one output; > 0 places the stiff material, otherwise the soft one.
  kStiffOrSoft,
  // (b) chapter 7's ten-material treatment: one output in [-1, 1] split into N equal bins, bin k
  // holding the k-th material in order of stiffness.
  kOrderedMaterials,
  // (c) chapter 2: output 0 > 0 means a voxel is present, then the largest of outputs 1..N
  // picks the material.
  kPresenceArgmax,
  // (d) chapter 3: thresholds at zero; output 0 present, output 1 muscle (else tissue),
  // output 2 picks muscle type A (> 0) or B.
  kHierarchical,
  // (e) chapter 4: thresholds at zero; output 0 present, output 1 the first trait (conductive),
  // output 2 the second (muscle): four materials, one per combination.
  kTwoTraits,
  // (f) chapters 5-6's body network: output 0 > 0 present, then output 1 > 0 the second material
  // (muscle), else the first (tissue).
  kPresenceBinary,
};

struct DecoderSpec {
  DecoderKind kind = DecoderKind::kStiffOrSoft;
  // kStiffOrSoft: materials[0] soft, materials[1] stiff. kOrderedMaterials: from most
  // compliant to stiffest. kPresenceArgmax: one per material output. kHierarchical: tissue,
  // muscle A, muscle B. kTwoTraits: neither trait, the first only, the second only,
  // both (chapter 4: insulating tissue, conductive tissue, insulating muscle, conductive muscle).
  // kPresenceBinary: tissue, muscle.
  std::vector<MaterialIndex> materials;
  // With an envelope, every occupied voxel of it is filled and every other voxel stays empty:
  // presence outputs are then ignored (resonance tuning keeps the part's shape).
  std::optional<VoxelLayout> envelope;

  // Throws InputError when the material list does not fit the kind.
  void validate() const;
  int outputs_needed() const;
};

VoxelLayout decode(const DecoderSpec& spec, const Eigen::ArrayXXd& outputs, const GridSize& grid, double voxel_size_m);

}  // namespace evovox::cppn
