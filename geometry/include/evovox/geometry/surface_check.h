#pragma once
// Checks that a triangle surface bounds a solid a printer can use, with CGAL: every edge shared by
// exactly two triangles in opposite directions (closed, consistently oriented), every vertex a
// single disk (manifold), no two triangles crossing, and the enclosed volume.

#include <cstddef>
#include <string>
#include <vector>

#include "evovox/geometry/triangle_surface.h"

namespace evovox::geometry {

struct SurfaceCheck {
  bool is_polygon_mesh = false;  // manifold edges and vertices, consistent orientation
  bool is_closed = false;        // no border edges
  // Pairs of triangles that cross or overlap. Triangles meeting only at a vertex or along an edge
  // that both have there (the touching sheets of a voxel union) are not intersections.
  std::size_t self_intersections = 0;
  // Signed: positive for outward-oriented surfaces. In cubic `unit_m` (0 unless closed).
  double volume = 0.0;
  std::vector<std::string> problems;  // in words, empty when the surface is a valid solid

  bool ok() const { return problems.empty(); }
};

SurfaceCheck check_surface(const TriangleSurface& surface);

}  // namespace evovox::geometry
