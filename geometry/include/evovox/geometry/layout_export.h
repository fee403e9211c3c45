#pragma once
// Printable exports of a multi-material layout: one closed body per material.

#include <filesystem>
#include <string>
#include <vector>

#include "evovox/geometry/three_mf.h"
#include "evovox/geometry/voxel_surface.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::geometry {

// One body per library material present in the layout, in library order, named after the
// material and coloured with its display colour. Faces between two materials appear in both
// bodies, so the bodies touch exactly. Throws InputError when the layout uses an index the
// library lacks or has no occupied voxel.
std::vector<MaterialBody> material_bodies(const VoxelLayout& layout, const MaterialLibrary& library,
                                          const SurfaceOptions& options = {});

// A file-name-safe form of a material name ("Tango Black+" -> "Tango_Black_").
std::string file_safe(const std::string& name);

}  // namespace evovox::geometry
