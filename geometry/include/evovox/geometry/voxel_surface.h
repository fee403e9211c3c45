#pragma once
// The boundary surface of a set of voxels, as a closed, manifold, outward-oriented triangle mesh.
//
// Slicers reject non-manifold input, and voxel unions are full of it: two voxels that meet only
// along an edge or at a corner would share that edge or vertex between two sheets of surface.
// The extraction gives every sheet its own copy of such a vertex, so each body is a proper
// 2-manifold whose sheets merely touch there. Coplanar unit squares can be merged into larger
// polygons (triangulated by CGAL's constrained Delaunay triangulation, keeping every vertex of the
// polygon's outline so neighbouring regions still share their edges exactly: no T-junctions).

#include <string>

#include "evovox/geometry/triangle_surface.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::geometry {

struct SurfaceOptions {
  // Merge coplanar faces into polygons where that needs fewer triangles than two per square.
  // The solid is unchanged; only the triangulation differs.
  bool merge_coplanar_faces = true;
  // Metres per output coordinate unit: 1e-3 writes millimetres (what slicers assume for STL).
  double unit_m = 1e-3;

  bool IsValid(std::string* error) const;
};

// The surface of all voxels holding `material` (a 1-based library index). A 2-D layout is a slab
// one voxel thick, as in the plane-stress model. Empty when no voxel holds the material.
TriangleSurface material_surface(const VoxelLayout& layout, MaterialIndex material, const SurfaceOptions& options = {});

// The surface of every occupied voxel, whatever its material (the design envelope).
TriangleSurface envelope_surface(const VoxelLayout& layout, const SurfaceOptions& options = {});

}  // namespace evovox::geometry
