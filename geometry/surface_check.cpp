#include "evovox/geometry/surface_check.h"

#include <utility>

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>
#include <CGAL/intersections.h>

namespace evovox::geometry {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using ExactKernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

ExactKernel::Point_3 exact_point(const std::array<double, 3>& p) { return {p[0], p[1], p[2]}; }

// Whether two triangles that CGAL reports as intersecting merely touch: their common part is a
// point that is a corner of both, or a segment that is an edge of both. Decided exactly.
bool only_touch(const std::array<std::array<double, 3>, 3>& a, const std::array<std::array<double, 3>, 3>& b) {
  const ExactKernel::Triangle_3 ta(exact_point(a[0]), exact_point(a[1]), exact_point(a[2]));
  const ExactKernel::Triangle_3 tb(exact_point(b[0]), exact_point(b[1]), exact_point(b[2]));
  const auto is_corner = [](const ExactKernel::Point_3& p, const ExactKernel::Triangle_3& t) {
    return p == t.vertex(0) || p == t.vertex(1) || p == t.vertex(2);
  };
  const auto common = CGAL::intersection(ta, tb);
  if (!common) return true;
  if (const auto* point = boost::get<ExactKernel::Point_3>(&*common)) {
    return is_corner(*point, ta) && is_corner(*point, tb);
  }
  if (const auto* segment = boost::get<ExactKernel::Segment_3>(&*common)) {
    return is_corner(segment->source(), ta) && is_corner(segment->target(), ta) && is_corner(segment->source(), tb) &&
           is_corner(segment->target(), tb);
  }
  return false;  // a shared area
}

}  // namespace

SurfaceCheck check_surface(const TriangleSurface& surface) {
  SurfaceCheck check;
  if (surface.triangles.empty()) {
    check.problems.push_back("the surface has no triangles");
    return check;
  }
  std::vector<Kernel::Point_3> points;
  points.reserve(surface.vertices.size());
  for (const auto& v : surface.vertices) points.emplace_back(v[0], v[1], v[2]);
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(surface.triangles.size());
  for (const auto& t : surface.triangles) {
    for (int index : t) {
      if (index < 0 || static_cast<std::size_t>(index) >= surface.vertices.size()) {
        check.problems.push_back("a triangle refers to vertex " + std::to_string(index) + " of " +
                                 std::to_string(surface.vertices.size()));
        return check;
      }
    }
    polygons.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
  }
  check.is_polygon_mesh = PMP::is_polygon_soup_a_polygon_mesh(polygons);
  if (!check.is_polygon_mesh) {
    check.problems.push_back(
        "not a manifold, consistently oriented mesh (an edge with more than two triangles or used twice in one "
        "direction, a vertex whose triangles do not form one disk, or a repeated vertex in a triangle)");
    return check;
  }
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  check.is_closed = CGAL::is_closed(mesh);
  if (!check.is_closed) check.problems.push_back("the surface is open (it has border edges)");

  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> pairs;
  PMP::self_intersections(mesh, std::back_inserter(pairs));
  const auto corners = [&](Mesh::Face_index f) {
    std::array<std::array<double, 3>, 3> t{};
    int k = 0;
    for (Mesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      const Kernel::Point_3& p = mesh.point(v);
      t[static_cast<std::size_t>(k++)] = {p.x(), p.y(), p.z()};
    }
    return t;
  };
  for (const auto& [f, g] : pairs) {
    if (!only_touch(corners(f), corners(g))) ++check.self_intersections;
  }
  if (check.self_intersections > 0) {
    check.problems.push_back(std::to_string(check.self_intersections) + " pairs of triangles intersect");
  }
  if (check.is_closed) {
    check.volume = PMP::volume(mesh);
    if (!(check.volume > 0.0)) check.problems.push_back("the enclosed volume is not positive (inward-facing normals)");
  }
  return check;
}

}  // namespace evovox::geometry
