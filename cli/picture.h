#pragma once
// Pictures of layouts as PNG files (libpng), for run directories and reports.

#include <filesystem>

#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::cli {

// One square block of `pixels_per_voxel` pixels per voxel, coloured with the library's display
// colours (paper-two: black stiff, white soft, as in the seed's figures 7.6-7.9), y up; a 3-D
// layout shows its z layers side by side. Empty voxels are light grey. Written atomically;
// throws InputError when the file cannot be written.
void write_layout_png(const VoxelLayout& layout, const MaterialLibrary& library, const std::filesystem::path& path,
                      int pixels_per_voxel = 12);

}  // namespace evovox::cli
