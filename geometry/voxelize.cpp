#include "evovox/geometry/voxelize.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <limits>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include "evovox/geometry/mesh_io.h"
#include "evovox/geometry/surface_check.h"
#include "evovox/materials/input_error.h"

namespace evovox::geometry {

bool VoxelizeOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (voxel_size_m < 0.0 || !std::isfinite(voxel_size_m)) {
    return fail("voxel_size_m must be 0 (use the resolution) or a positive length in metres");
  }
  if (voxel_size_m == 0.0 && (resolution < 1 || resolution > 2000)) {
    return fail("resolution must lie in 1..2000 voxels along the longest side (got " + std::to_string(resolution) + ")");
  }
  if (max_voxels < 1) return fail("max_voxels must be at least 1");
  return true;
}

VoxelizeResult voxelize(const TriangleSurface& surface, const VoxelizeOptions& options, const std::string& origin) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
  std::string error;
  if (!options.IsValid(&error)) throw InputError(origin + ": " + error);
  const SurfaceCheck check = check_surface(surface);
  if (!check.ok()) {
    std::string reasons;
    for (const std::string& p : check.problems) reasons += (reasons.empty() ? "" : "; ") + p;
    throw InputError(origin + ": cannot voxelise, the mesh does not bound a solid: " + reasons);
  }

  std::array<double, 3> lo{}, hi{};
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  for (const auto& v : surface.vertices)
    for (std::size_t k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  const double longest = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  // The voxel edge in file units.
  const double h = options.voxel_size_m > 0.0 ? options.voxel_size_m / surface.unit_m : longest / options.resolution;
  // The layout's own range for a voxel edge, checked here to name the mesh and its extent.
  const double edge_m = h * surface.unit_m;
  if (!(edge_m >= 1e-9 && edge_m <= 100.0)) {
    char text[200];
    std::snprintf(text, sizeof text,
                  ": the mesh spans %.6g m; its voxels would be %.6g m, outside the allowed 1e-9 .. 100 m (check --unit, "
                  "--resolution or --voxel-size)",
                  longest * surface.unit_m, edge_m);
    throw InputError(origin + text);
  }
  GridSize size;
  std::array<int*, 3> dims{&size.nx, &size.ny, &size.nz};
  for (std::size_t k = 0; k < 3; ++k) {
    // A side that is a whole number of voxels (up to rounding) gets exactly that many.
    const double n = (hi[k] - lo[k]) / h;
    const double cells = std::max(1.0, std::ceil(n - 1e-9 * std::max(1.0, n)));
    if (cells > static_cast<double>(options.max_voxels)) {
      throw InputError(origin + ": the voxel size gives more than " + std::to_string(options.max_voxels) + " voxels");
    }
    *dims[k] = static_cast<int>(cells);
  }
  if (size.count() > options.max_voxels) {
    throw InputError(origin + ": the voxel size gives " + std::to_string(size.count()) + " voxels, more than the limit " +
                     std::to_string(options.max_voxels));
  }

  std::vector<Kernel::Point_3> points;
  for (const auto& v : surface.vertices) points.emplace_back(v[0], v[1], v[2]);
  std::vector<std::vector<std::size_t>> polygons;
  for (const auto& t : surface.triangles) {
    polygons.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
  }
  Mesh mesh;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  const CGAL::Side_of_triangle_mesh<Mesh, Kernel> side(mesh);

  VoxelizeResult result;
  result.layout = VoxelLayout(size, h * surface.unit_m);
  result.origin_m = {lo[0] * surface.unit_m, lo[1] * surface.unit_m, lo[2] * surface.unit_m};
  for (int z = 0; z < size.nz; ++z)
    for (int y = 0; y < size.ny; ++y)
      for (int x = 0; x < size.nx; ++x) {
        const Kernel::Point_3 centre(lo[0] + (x + 0.5) * h, lo[1] + (y + 0.5) * h, lo[2] + (z + 0.5) * h);
        if (side(centre) != CGAL::ON_UNBOUNDED_SIDE) {
          result.layout.set(x, y, z, MaterialIndex{1});
          ++result.inside_voxels;
        }
      }
  if (result.inside_voxels == 0) {
    throw InputError(origin + ": no voxel centre lies inside the mesh at this resolution; use a finer one");
  }
  result.face_connected_pieces = result.layout.face_connected_components();
  return result;
}

VoxelizeResult voxelize_file(const std::filesystem::path& path, double unit_m, const VoxelizeOptions& options) {
  return voxelize(read_surface_file(path, unit_m), options, path.string());
}

}  // namespace evovox::geometry
