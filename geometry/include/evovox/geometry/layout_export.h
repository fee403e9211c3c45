#pragma once
// Printable exports of a multi-material layout: one closed body per material.

#include <filesystem>
#include <string>
#include <vector>

#include "evovox/geometry/three_mf.h"
#include "evovox/geometry/voxel_surface.h"
#include "evovox/materials/grading.h"
#include "evovox/materials/material_library.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::geometry {

// One body per library material present in the layout, in library order, named after the
// material and coloured with its display colour. Faces between two materials appear in both
// bodies, so the bodies touch exactly. Throws InputError when the layout uses an index the
// library lacks or has no occupied voxel.
std::vector<MaterialBody> material_bodies(const VoxelLayout& layout, const MaterialLibrary& library,
                                          const SurfaceOptions& options = {});

// A graded layout's bodies: the voxels of one material at one mixture level form one body, named
// "A 70% + B 30%" and coloured in proportion, so that a printer's software can assign each a
// premixed resin (PolyJet "digital materials" are such fixed mixtures). Fractions are rounded to
// 1 / `levels` steps (levels 10: 0 %, 10 %, ..., 100 %); a voxel rounded to 0 is its own material,
// one rounded to 1 the second material. Bodies in order of material, then fraction. (The 3MF
// Materials extension's composite materials would say the same per triangle, but Debian's
// lib3mf 1.8 cannot write them.)
std::vector<MaterialBody> graded_bodies(const VoxelLayout& layout, const MaterialLibrary& library, const Grading& grading,
                                        int levels, const SurfaceOptions& options = {});

// A file-name-safe form of a material name ("Tango Black+" -> "Tango_Black_").
std::string file_safe(const std::string& name);

}  // namespace evovox::geometry
