#include "evovox/geometry/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/STL.h>
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>

#include "evovox/materials/input_error.h"

namespace evovox::geometry {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
namespace PMP = CGAL::Polygon_mesh_processing;

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

void write_stl(const TriangleSurface& surface, const std::filesystem::path& path, bool binary) {
  std::vector<Point> points;
  points.reserve(surface.vertices.size());
  for (const auto& v : surface.vertices) points.emplace_back(v[0], v[1], v[2]);
  std::vector<std::array<std::size_t, 3>> triangles;
  triangles.reserve(surface.triangles.size());
  for (const auto& t : surface.triangles) {
    triangles.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
  }
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  const bool written =
      CGAL::IO::write_STL(tmp.string(), points, triangles, CGAL::parameters::use_binary_mode(binary).stream_precision(17));
  if (!written) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw InputError(path.string() + ": cannot write the STL file");
  }
  std::filesystem::rename(tmp, path);
}

TriangleSurface read_surface_file(const std::filesystem::path& path, double unit_m) {
  const std::string ext = lower_extension(path);
  if (ext != ".stl" && ext != ".off" && ext != ".obj" && ext != ".ply") {
    throw InputError(path.string() + ": unknown mesh format '" + ext + "' (allowed: .stl, .off, .obj, .ply)");
  }
  if (!std::filesystem::is_regular_file(path)) throw InputError(path.string() + ": no such file");
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(path.string(), points, polygons) || polygons.empty()) {
    throw InputError(path.string() + ": cannot read a triangle mesh from this file (unreadable or empty)");
  }
  for (const auto& polygon : polygons) {
    if (polygon.size() < 3) throw InputError(path.string() + ": a face has fewer than three corners");
  }
  const bool all_triangles =
      std::all_of(polygons.begin(), polygons.end(), [](const auto& polygon) { return polygon.size() == 3; });
  if (!all_triangles && PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
    CGAL::Surface_mesh<Point> mesh;
    PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
    PMP::triangulate_faces(mesh);
    points.clear();
    polygons.clear();
    for (auto v : mesh.vertices()) points.push_back(mesh.point(v));
    for (auto f : mesh.faces()) {
      std::vector<std::size_t> polygon;
      for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) polygon.push_back(static_cast<std::size_t>(v));
      polygons.push_back(polygon);
    }
  }
  TriangleSurface surface;
  surface.unit_m = unit_m;
  surface.vertices.reserve(points.size());
  for (const Point& p : points) surface.vertices.push_back({p.x(), p.y(), p.z()});
  for (const auto& polygon : polygons) {
    // Non-triangular faces of a soup that is not a mesh: fan them, the checks will refuse the file.
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k) {
      surface.triangles.push_back(
          {static_cast<int>(polygon[0]), static_cast<int>(polygon[k]), static_cast<int>(polygon[k + 1])});
    }
  }
  return surface;
}

}  // namespace evovox::geometry
