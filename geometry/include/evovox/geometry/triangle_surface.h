#pragma once
// An indexed triangle surface: the common currency of the exporters, the checks and the
// voxeliser. Positions are in the unit the surface was made in (see `unit_m`).

#include <array>
#include <cstddef>
#include <vector>

namespace evovox::geometry {

struct TriangleSurface {
  std::vector<std::array<double, 3>> vertices;
  // Vertex indices, counter-clockwise seen from outside (outward normals by the right-hand rule).
  std::vector<std::array<int, 3>> triangles;
  // Metres per coordinate unit: 1 for metres, 1e-3 for millimetres.
  double unit_m = 1.0;

  std::size_t triangle_count() const { return triangles.size(); }
  std::size_t vertex_count() const { return vertices.size(); }
};

}  // namespace evovox::geometry
