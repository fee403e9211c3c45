#pragma once
// 3MF (3D Manufacturing Format) packages through lib3mf: one mesh object per material, each
// assigned a named base material with its display colour, and the unit recorded in the model.

#include <filesystem>
#include <string>
#include <vector>

#include "evovox/geometry/triangle_surface.h"
#include "evovox/materials/material.h"

namespace evovox::geometry {

struct MaterialBody {
  std::string name;  // the object's and its base material's name
  Rgb color;
  TriangleSurface surface;
  // Filled by read_3mf: the name of the base material the object is assigned to.
  std::string base_material;
  // Voxels the body is made of (filled by the layout exports; 0 when read back).
  std::size_t voxels = 0;
};

// The surfaces' unit_m must be 1e-3 (millimetres) or 1 (metres), the same for all bodies.
// Written to a temporary file and renamed. Throws InputError naming the path on failure.
void write_3mf(const std::vector<MaterialBody>& bodies, const std::filesystem::path& path);

// Reads every mesh object back, with the base material assigned to it. Throws InputError naming
// the file when lib3mf cannot read it.
std::vector<MaterialBody> read_3mf(const std::filesystem::path& path);

}  // namespace evovox::geometry
