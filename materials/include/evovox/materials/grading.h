#pragma once
// Graded voxels: a layout may hold, per voxel, a fraction of a second material (the continuous
// results of the gradient methods, or any layout with fractions), for printers that mix resins.
// A layout file stores it as an optional field "grading": {"to": material index, "fractions":
// [one number in [0, 1] per grid voxel, VoxelLayout order]}; a voxel of material m with fraction
// f holds (1 - f) of m and f of `to`; empty voxels have fraction 0. Commands that know nothing of
// grading read the voxel's own material (the field is ignored by the layout reader).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "evovox/materials/voxel_layout.h"

namespace evovox {

struct Grading {
  MaterialIndex to = kEmptyVoxel;
  std::vector<double> fractions;  // per grid voxel
  // Voxels holding some of `to` and some of their own material (0 < f < 1, own material not `to`).
  std::size_t mixed_count(const VoxelLayout& layout) const;
};

// The "grading" field of a layout document, if it has one, checked against `layout` and a
// library of `library_size` materials. Throws InputError naming `origin` and the field.
std::optional<Grading> grading_from_json_text(const std::string& text, const std::string& origin,
                                              const VoxelLayout& layout, std::size_t library_size);
std::optional<Grading> load_grading(const std::filesystem::path& path, const VoxelLayout& layout,
                                    std::size_t library_size);

// The layout document (layout.to_json_text()) with the grading field added.
std::string graded_layout_json_text(const VoxelLayout& layout, const Grading& grading);

}  // namespace evovox
