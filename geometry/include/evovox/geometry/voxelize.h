#pragma once
// Design envelopes from real parts: which voxel centres of a regular grid lie inside a closed
// triangle mesh (CGAL's Side_of_triangle_mesh, exact predicates).

#include <array>
#include <filesystem>
#include <string>

#include "evovox/geometry/triangle_surface.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::geometry {

struct VoxelizeOptions {
  // Voxels along the longest side of the mesh's bounding box. Used when voxel_size_m is 0.
  int resolution = 40;
  // Voxel edge in metres; when positive it overrides `resolution`.
  double voxel_size_m = 0.0;
  // Refuse grids larger than this many voxels (a typo in --voxel-size should not eat the memory).
  std::size_t max_voxels = 50'000'000;

  bool IsValid(std::string* error) const;
};

struct VoxelizeResult {
  VoxelLayout layout;                 // every inside voxel holds material 1
  std::array<double, 3> origin_m{};   // the grid's minimum corner, in the mesh's frame
  std::size_t inside_voxels = 0;
  int face_connected_pieces = 0;      // more than 1: the part splits at this resolution
};

// Throws InputError naming `origin` (the file) and the problem when the surface is open,
// non-manifold, self-intersecting or inside out, or the options are invalid.
VoxelizeResult voxelize(const TriangleSurface& surface, const VoxelizeOptions& options, const std::string& origin);

// Reads the file (see read_surface_file; `unit_m` metres per file unit) and voxelises it.
VoxelizeResult voxelize_file(const std::filesystem::path& path, double unit_m, const VoxelizeOptions& options);

}  // namespace evovox::geometry
