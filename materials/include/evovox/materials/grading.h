#pragma once
// Graded voxels: a layout may hold, per voxel, a fraction of a second material (the continuous
// results of the gradient methods, or any layout with fractions), for printers that mix resins.
// A layout file stores it as an optional field "grading": {"to": material index, "fractions":
// [one number in [0, 1] per grid voxel, VoxelLayout order]}; a voxel of material m with fraction
// f holds (1 - f) of m and f of `to`; empty voxels have fraction 0. Commands that know nothing of
// grading refuse a graded file (refuse_graded_layout) rather than read the voxels' own materials.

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
  // Voxels holding any of `to` beside their own material (f > 0, f = 1 included): 0 means the
  // layout's own materials describe the part.
  std::size_t graded_count(const VoxelLayout& layout) const;
  // The "grading" field's value, as JSON text on one line.
  std::string to_json_text() const;
};

// The "grading" field of a layout document, if it has one, checked against `layout` and a
// library of `library_size` materials. Throws InputError naming `origin` and the field.
std::optional<Grading> grading_from_json_text(const std::string& text, const std::string& origin,
                                              const VoxelLayout& layout, std::size_t library_size);
std::optional<Grading> load_grading(const std::filesystem::path& path, const VoxelLayout& layout,
                                    std::size_t library_size);

// The grading of a layout file when it grades any voxel (graded_count > 0; only the JSON layout
// format carries one); nullopt when the file's own materials describe the part.
std::optional<Grading> load_part_grading(const std::filesystem::path& path, const VoxelLayout& layout,
                                         std::size_t library_size);

// For commands that model one material per voxel: throws InputError naming `path`, the number of
// graded voxels and `why`, when the layout file grades any voxel (a JSON file's "grading" field
// with graded_count > 0), instead of reading the part as its voxels' own materials.
void refuse_graded_layout(const std::filesystem::path& path, const VoxelLayout& layout, std::size_t library_size,
                          const std::string& why);

// The layout document (layout.to_json_text()) with the grading field added.
std::string graded_layout_json_text(const VoxelLayout& layout, const Grading& grading);

}  // namespace evovox
