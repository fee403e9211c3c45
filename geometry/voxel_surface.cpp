#include "evovox/geometry/voxel_surface.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <numeric>
#include <set>
#include <utility>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include "evovox/materials/input_error.h"

namespace evovox::geometry {

bool SurfaceOptions::IsValid(std::string* error) const {
  if (!(unit_m > 0.0) || !std::isfinite(unit_m)) {
    if (error) *error = "unit_m must be a positive length in metres (got " + std::to_string(unit_m) + ")";
    return false;
  }
  return true;
}

namespace {

using Point = std::array<int, 3>;  // a grid point (voxel corner), in voxel edges

// One unit square of boundary between a voxel inside the body and one outside.
struct Face {
  Point voxel;
  int axis = 0;    // the normal's axis
  int sign = 1;    // +1: the normal points towards +axis
  std::array<Point, 4> corners;  // counter-clockwise seen from outside
};

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), std::size_t{0}); }
  std::size_t find(std::size_t i) {
    while (parent_[i] != i) {
      parent_[i] = parent_[parent_[i]];
      i = parent_[i];
    }
    return i;
  }
  // The smaller root wins, so the result does not depend on the order of unions.
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (b < a) std::swap(a, b);
    parent_[b] = a;
  }

 private:
  std::vector<std::size_t> parent_;
};

Face make_face(const Point& voxel, int axis, int sign) {
  Face f;
  f.voxel = voxel;
  f.axis = axis;
  f.sign = sign;
  // u, v complete `axis` to a right-handed frame (u x v = axis), so (0,0),(1,0),(1,1),(0,1) in
  // (u, v) is counter-clockwise seen from +axis.
  const int u = (axis + 1) % 3;
  const int v = (axis + 2) % 3;
  static constexpr std::array<std::array<int, 2>, 4> kPositive{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
  static constexpr std::array<std::array<int, 2>, 4> kNegative{{{0, 0}, {0, 1}, {1, 1}, {1, 0}}};
  const auto& pattern = sign > 0 ? kPositive : kNegative;
  for (int c = 0; c < 4; ++c) {
    Point p = voxel;
    if (sign > 0) p[static_cast<std::size_t>(axis)] += 1;
    p[static_cast<std::size_t>(u)] += pattern[static_cast<std::size_t>(c)][0];
    p[static_cast<std::size_t>(v)] += pattern[static_cast<std::size_t>(c)][1];
    f.corners[static_cast<std::size_t>(c)] = p;
  }
  return f;
}

// Where a face's edge lies: the lattice point it starts from (its smaller end) and its axis.
struct EdgeUse {
  std::uint64_t key = 0;
  std::size_t face = 0;
  int slot_at_low = 0;   // the face's corner slot at the edge's smaller end
  int slot_at_high = 0;  // ... and at its larger end
};

class SurfaceBuilder {
 public:
  SurfaceBuilder(const VoxelLayout& layout, std::function<bool(MaterialIndex)> inside, const SurfaceOptions& options)
      : layout_(layout), inside_(std::move(inside)), options_(options) {
    std::string error;
    if (!options.IsValid(&error)) throw InputError("surface options: " + error);
  }

  TriangleSurface build() {
    collect_faces();
    pair_faces_across_edges();
    assign_vertices();
    TriangleSurface surface;
    surface.unit_m = options_.unit_m;
    const double scale = layout_.voxel_size_m() / options_.unit_m;
    surface.vertices.resize(vertex_points_.size());
    for (std::size_t i = 0; i < vertex_points_.size(); ++i) {
      for (std::size_t k = 0; k < 3; ++k) surface.vertices[i][k] = vertex_points_[i][k] * scale;
    }
    if (options_.merge_coplanar_faces) {
      triangulate_merged_regions(surface);
    } else {
      for (std::size_t f = 0; f < faces_.size(); ++f) emit_square(f, surface);
    }
    return surface;
  }

 private:
  bool inside_at(int x, int y, int z) const {
    return layout_.contains(x, y, z) && inside_(layout_.at(x, y, z));
  }

  void collect_faces() {
    const GridSize g = layout_.size();
    for (int z = 0; z < g.nz; ++z)
      for (int y = 0; y < g.ny; ++y)
        for (int x = 0; x < g.nx; ++x) {
          if (!inside_at(x, y, z)) continue;
          const Point voxel{x, y, z};
          for (int axis = 0; axis < 3; ++axis)
            for (int sign : {-1, 1}) {
              Point n = voxel;
              n[static_cast<std::size_t>(axis)] += sign;
              if (!inside_at(n[0], n[1], n[2])) faces_.push_back(make_face(voxel, axis, sign));
            }
        }
  }

  std::uint64_t lattice_index(const Point& p) const {
    const GridSize g = layout_.size();
    return static_cast<std::uint64_t>(p[0]) +
           static_cast<std::uint64_t>(g.nx + 1) *
               (static_cast<std::uint64_t>(p[1]) + static_cast<std::uint64_t>(g.ny + 1) * static_cast<std::uint64_t>(p[2]));
  }

  // Across every boundary edge, decides which faces continue the same sheet of surface. Two
  // faces meet at an ordinary edge; four meet where two voxels touch only along that edge, and
  // then each voxel's own two faces belong together.
  void pair_faces_across_edges() {
    std::vector<EdgeUse> uses;
    uses.reserve(faces_.size() * 4);
    for (std::size_t f = 0; f < faces_.size(); ++f) {
      for (int c = 0; c < 4; ++c) {
        const Point& a = faces_[f].corners[static_cast<std::size_t>(c)];
        const Point& b = faces_[f].corners[static_cast<std::size_t>((c + 1) % 4)];
        int axis = 0;
        while (a[static_cast<std::size_t>(axis)] == b[static_cast<std::size_t>(axis)]) ++axis;
        const bool a_low = a[static_cast<std::size_t>(axis)] < b[static_cast<std::size_t>(axis)];
        EdgeUse use;
        use.key = lattice_index(a_low ? a : b) * 3 + static_cast<std::uint64_t>(axis);
        use.face = f;
        use.slot_at_low = a_low ? c : (c + 1) % 4;
        use.slot_at_high = a_low ? (c + 1) % 4 : c;
        uses.push_back(use);
      }
    }
    std::sort(uses.begin(), uses.end(), [](const EdgeUse& l, const EdgeUse& r) {
      return l.key != r.key ? l.key < r.key : l.face < r.face;
    });
    corner_sets_ = std::make_unique<UnionFind>(faces_.size() * 4);
    neighbours_.assign(faces_.size(), {});
    for (std::size_t begin = 0; begin < uses.size();) {
      std::size_t end = begin;
      while (end < uses.size() && uses[end].key == uses[begin].key) ++end;
      const std::size_t count = end - begin;
      assert((count == 2 || count == 4) && "a boundary edge is shared by two or four unit faces");
      if (count == 2) {
        join(uses[begin], uses[begin + 1]);
      } else {
        // Two voxels of the body touch only along this edge. Pairing each voxel's own two faces
        // keeps them apart, which needs the two sheets to part at one end of the edge at least.
        // Where the two voxels are joined through the body around both ends, both ends are one
        // sheet and the two would share the edge; then the faces around each outside cell are
        // paired instead (the outside cells are never joined around an end where the voxels are).
        const Point& low = faces_[uses[begin].face].corners[static_cast<std::size_t>(uses[begin].slot_at_low)];
        const int axis = static_cast<int>(uses[begin].key % 3);
        Point high = low;
        high[static_cast<std::size_t>(axis)] += 1;
        const Point& a = faces_[uses[begin].face].voxel;
        Point b = a;
        for (std::size_t i = begin + 1; i < end; ++i) {
          if (faces_[uses[i].face].voxel != a) b = faces_[uses[i].face].voxel;
        }
        const bool by_voxel = !joined_around(low, a, b) || !joined_around(high, a, b);
        for (std::size_t i = begin; i < end; ++i)
          for (std::size_t j = i + 1; j < end; ++j) {
            const Face& fi = faces_[uses[i].face];
            const Face& fj = faces_[uses[j].face];
            if (by_voxel ? fi.voxel == fj.voxel : outside_cell(fi) == outside_cell(fj)) join(uses[i], uses[j]);
          }
      }
      begin = end;
    }
  }

  // The cell on the outer side of a face.
  static Point outside_cell(const Face& f) {
    Point cell = f.voxel;
    cell[static_cast<std::size_t>(f.axis)] += f.sign;
    return cell;
  }

  // Whether body voxels `a` and `b` are joined through faces of body voxels among the eight
  // cells around lattice point `p`.
  bool joined_around(const Point& p, const Point& a, const Point& b) const {
    std::array<bool, 8> inside{}, reached{};
    const auto index_of = [&](const Point& c) {
      return (c[0] - p[0] + 1) + 2 * (c[1] - p[1] + 1) + 4 * (c[2] - p[2] + 1);
    };
    for (int k = 0; k < 8; ++k) inside[static_cast<std::size_t>(k)] =
        inside_at(p[0] - 1 + (k & 1), p[1] - 1 + ((k >> 1) & 1), p[2] - 1 + ((k >> 2) & 1));
    std::vector<int> stack{index_of(a)};
    reached[static_cast<std::size_t>(index_of(a))] = true;
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      for (int bit : {1, 2, 4}) {  // the three face neighbours within the 2x2x2 block
        const int n = k ^ bit;
        if (inside[static_cast<std::size_t>(n)] && !reached[static_cast<std::size_t>(n)]) {
          reached[static_cast<std::size_t>(n)] = true;
          stack.push_back(n);
        }
      }
    }
    return reached[static_cast<std::size_t>(index_of(b))];
  }

  void join(const EdgeUse& a, const EdgeUse& b) {
    corner_sets_->unite(a.face * 4 + static_cast<std::size_t>(a.slot_at_low),
                        b.face * 4 + static_cast<std::size_t>(b.slot_at_low));
    corner_sets_->unite(a.face * 4 + static_cast<std::size_t>(a.slot_at_high),
                        b.face * 4 + static_cast<std::size_t>(b.slot_at_high));
    neighbours_[a.face].push_back(b.face);
    neighbours_[b.face].push_back(a.face);
  }

  // One output vertex per set of face corners joined through shared edges: a vertex where two
  // sheets touch gets one copy per sheet. Numbered in order of first use, so deterministic.
  void assign_vertices() {
    corner_vertex_.assign(faces_.size() * 4, -1);
    std::vector<int> root_vertex(faces_.size() * 4, -1);
    for (std::size_t f = 0; f < faces_.size(); ++f)
      for (std::size_t c = 0; c < 4; ++c) {
        const std::size_t root = corner_sets_->find(f * 4 + c);
        if (root_vertex[root] < 0) {
          root_vertex[root] = static_cast<int>(vertex_points_.size());
          vertex_points_.push_back(faces_[f].corners[c]);
        }
        corner_vertex_[f * 4 + c] = root_vertex[root];
      }
  }

  int vertex_of(std::size_t face, int corner) const {
    return corner_vertex_[face * 4 + static_cast<std::size_t>(corner)];
  }

  void emit_square(std::size_t f, TriangleSurface& surface) const {
    surface.triangles.push_back({vertex_of(f, 0), vertex_of(f, 1), vertex_of(f, 2)});
    surface.triangles.push_back({vertex_of(f, 0), vertex_of(f, 2), vertex_of(f, 3)});
  }

  // A planar region's outline: its unit boundary edges as vertex -> next vertex (the faces'
  // counter-clockwise order carries over, holes run the other way).
  struct Outline {
    std::vector<std::size_t> faces;
    bool mergeable = false;  // no pinch: every outline lattice point carries one vertex copy
    std::map<int, int> next;
    std::map<int, std::pair<int, int>> point_of;  // vertex -> (u, v)
    std::set<std::pair<int, int>> cells;          // (u, v) of each unit square
  };

  Outline outline_of(const std::vector<std::size_t>& region) const {
    Outline o;
    o.faces = region;
    const Face& first = faces_[region.front()];
    const std::size_t u = static_cast<std::size_t>((first.axis + 1) % 3);
    const std::size_t v = static_cast<std::size_t>((first.axis + 2) % 3);
    for (std::size_t f : region) o.cells.insert({faces_[f].voxel[u], faces_[f].voxel[v]});
    if (region.size() < 2) return o;
    std::map<std::pair<int, int>, int> vertex_at;
    for (std::size_t f : region) {
      const Face& face = faces_[f];
      for (int c = 0; c < 4; ++c) {
        const Point& a = face.corners[static_cast<std::size_t>(c)];
        const Point& b = face.corners[static_cast<std::size_t>((c + 1) % 4)];
        if (edge_interior_to_region(face, a, b, o.cells)) continue;
        const int va = vertex_of(f, c);
        const int vb = vertex_of(f, (c + 1) % 4);
        for (const auto& [p, vertex] : {std::pair{std::pair{a[u], a[v]}, va}, std::pair{std::pair{b[u], b[v]}, vb}}) {
          const auto [it, inserted] = vertex_at.emplace(p, vertex);
          if (!inserted && it->second != vertex) return o;  // two copies at one point: a pinch
          o.point_of[vertex] = p;
        }
        if (!o.next.emplace(va, vb).second) return o;
      }
    }
    o.mergeable = true;
    return o;
  }

  // Whether the outline runs straight through `vertex` (its two outline edges are collinear).
  static bool straight_through(const Outline& o, int vertex, const std::map<int, int>& previous) {
    const auto p = o.point_of.at(vertex);
    const auto n = o.point_of.at(o.next.at(vertex));
    const auto q = o.point_of.at(previous.at(vertex));
    return (n.first - p.first) == (p.first - q.first) && (n.second - p.second) == (p.second - q.second);
  }

  // Regions: faces with the same outward direction joined through shared edges (hence coplanar).
  // A vertex where exactly two merged regions meet along a straight line lies inside a longer
  // edge of both and is dropped from both, so their triangulations still share every edge.
  void triangulate_merged_regions(TriangleSurface& surface) {
    UnionFind regions(faces_.size());
    for (std::size_t f = 0; f < faces_.size(); ++f)
      for (std::size_t g : neighbours_[f]) {
        if (faces_[g].axis == faces_[f].axis && faces_[g].sign == faces_[f].sign) regions.unite(f, g);
      }
    std::map<std::size_t, std::vector<std::size_t>> members;  // ordered by root: deterministic output
    for (std::size_t f = 0; f < faces_.size(); ++f) members[regions.find(f)].push_back(f);
    std::vector<Outline> outlines;
    for (const auto& [root, region] : members) outlines.push_back(outline_of(region));

    // Regions touching each vertex; a vertex is removable when exactly two merged regions meet
    // there and both outlines pass straight through it.
    std::vector<std::vector<std::size_t>> regions_at(vertex_points_.size());
    for (std::size_t r = 0; r < outlines.size(); ++r)
      for (std::size_t f : outlines[r].faces)
        for (int c = 0; c < 4; ++c) {
          auto& list = regions_at[static_cast<std::size_t>(vertex_of(f, c))];
          if (std::find(list.begin(), list.end(), r) == list.end()) list.push_back(r);
        }
    std::vector<std::map<int, int>> previous(outlines.size());
    for (std::size_t r = 0; r < outlines.size(); ++r)
      for (const auto& [a, b] : outlines[r].next) previous[r][b] = a;
    // A lattice point with several vertex copies is where sheets touch; keeping it everywhere
    // keeps every contact between sheets at a common corner of the triangles involved.
    std::map<Point, int> copies;
    for (const Point& p : vertex_points_) ++copies[p];
    std::vector<char> removable(vertex_points_.size(), 0);
    for (std::size_t vertex = 0; vertex < vertex_points_.size(); ++vertex) {
      const auto& list = regions_at[vertex];
      if (list.size() != 2 || copies[vertex_points_[vertex]] > 1) continue;
      bool ok = true;
      for (std::size_t r : list) {
        const Outline& o = outlines[r];
        ok = ok && o.mergeable && o.next.count(static_cast<int>(vertex)) &&
             straight_through(o, static_cast<int>(vertex), previous[r]);
      }
      removable[vertex] = ok ? 1 : 0;
    }

    for (const Outline& o : outlines) {
      if (!o.mergeable || !triangulate_region(o, removable, surface)) {
        for (std::size_t f : o.faces) emit_square(f, surface);
      }
    }
    drop_unused_vertices(surface);
  }

  // Triangulates one planar region from its outline alone (CGAL's constrained Delaunay
  // triangulation, no added points).
  bool triangulate_region(const Outline& o, const std::vector<char>& removable, TriangleSurface& surface) const {
    using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
    using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel>;
    const Face& first = faces_[o.faces.front()];
    std::map<std::pair<int, int>, int> vertex_at;
    std::vector<std::pair<int, int>> constraints;  // vertex pairs
    std::size_t kept_outline = 0;
    for (const auto& [start, unused] : o.next) {
      if (removable[static_cast<std::size_t>(start)]) continue;
      ++kept_outline;
      int end = o.next.at(start);
      while (removable[static_cast<std::size_t>(end)]) end = o.next.at(end);
      constraints.push_back({start, end});
      vertex_at[o.point_of.at(start)] = start;
    }
    // A closed outline turns at three or more points, and turning points are never removable;
    // the other region at a removed vertex relies on this one dropping it too.
    assert(kept_outline >= 3 && "an outline loop lost all its corners");
    if (kept_outline < 3) return false;
    Cdt cdt;
    for (const auto& [a, b] : constraints) {
      const auto pa = o.point_of.at(a);
      const auto pb = o.point_of.at(b);
      cdt.insert_constraint(Kernel::Point_2(pa.first, pa.second), Kernel::Point_2(pb.first, pb.second));
    }
    std::vector<std::array<int, 3>> triangles;
    for (auto face = cdt.finite_faces_begin(); face != cdt.finite_faces_end(); ++face) {
      std::array<std::pair<int, int>, 3> p;
      for (int k = 0; k < 3; ++k) {
        const Kernel::Point_2& q = face->vertex(k)->point();
        p[static_cast<std::size_t>(k)] = {static_cast<int>(std::lround(q.x())), static_cast<int>(std::lround(q.y()))};
      }
      // The centroid lies strictly inside the triangle, which no outline edge crosses, so the
      // unit square under it tells whether the triangle belongs to the region.
      const double cu = (p[0].first + p[1].first + p[2].first) / 3.0;
      const double cv = (p[0].second + p[1].second + p[2].second) / 3.0;
      if (!o.cells.count({static_cast<int>(std::floor(cu)), static_cast<int>(std::floor(cv))})) continue;
      const long orientation = static_cast<long>(p[1].first - p[0].first) * (p[2].second - p[0].second) -
                               static_cast<long>(p[1].second - p[0].second) * (p[2].first - p[0].first);
      assert(orientation != 0 && "a constrained Delaunay triangle is never degenerate");
      std::array<int, 3> t{vertex_at.at(p[0]), vertex_at.at(p[1]), vertex_at.at(p[2])};
      // (u, v, axis) is right-handed: counter-clockwise in (u, v) faces +axis.
      if ((orientation > 0) != (first.sign > 0)) std::swap(t[1], t[2]);
      triangles.push_back(t);
    }
    surface.triangles.insert(surface.triangles.end(), triangles.begin(), triangles.end());
    return true;
  }

  // Renumbers the vertices still used by a triangle, keeping their order.
  static void drop_unused_vertices(TriangleSurface& surface) {
    std::vector<int> new_index(surface.vertices.size(), -1);
    for (const auto& t : surface.triangles)
      for (int v : t) new_index[static_cast<std::size_t>(v)] = 0;
    std::vector<std::array<double, 3>> kept;
    for (std::size_t i = 0; i < surface.vertices.size(); ++i) {
      if (new_index[i] < 0) continue;
      new_index[i] = static_cast<int>(kept.size());
      kept.push_back(surface.vertices[i]);
    }
    for (auto& t : surface.triangles)
      for (int& v : t) v = new_index[static_cast<std::size_t>(v)];
    surface.vertices = std::move(kept);
  }

  // Whether the unit edge a-b of `face` has the region on both sides (then it is not outline).
  static bool edge_interior_to_region(const Face& face, const Point& a, const Point& b,
                                      const std::set<std::pair<int, int>>& cells) {
    const std::size_t u = static_cast<std::size_t>((face.axis + 1) % 3);
    const std::size_t v = static_cast<std::size_t>((face.axis + 2) % 3);
    // The neighbouring cell across the edge, in the plane.
    int du = 0;
    int dv = 0;
    if (a[u] == b[u]) {
      du = a[u] == face.voxel[u] ? -1 : 1;
    } else {
      dv = a[v] == face.voxel[v] ? -1 : 1;
    }
    return cells.count({face.voxel[u] + du, face.voxel[v] + dv}) > 0;
  }

  const VoxelLayout& layout_;
  std::function<bool(MaterialIndex)> inside_;
  SurfaceOptions options_;
  std::vector<Face> faces_;
  std::unique_ptr<UnionFind> corner_sets_;
  std::vector<std::vector<std::size_t>> neighbours_;  // faces continuing the same sheet
  std::vector<int> corner_vertex_;
  std::vector<Point> vertex_points_;
};

}  // namespace

TriangleSurface material_surface(const VoxelLayout& layout, MaterialIndex material, const SurfaceOptions& options) {
  if (material == kEmptyVoxel) throw InputError("material_surface: material index 0 means empty; materials start at 1");
  return SurfaceBuilder(layout, [material](MaterialIndex m) { return m == material; }, options).build();
}

TriangleSurface envelope_surface(const VoxelLayout& layout, const SurfaceOptions& options) {
  return SurfaceBuilder(layout, [](MaterialIndex m) { return m != kEmptyVoxel; }, options).build();
}

}  // namespace evovox::geometry
