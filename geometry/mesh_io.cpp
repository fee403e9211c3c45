#include "evovox/geometry/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/STL.h>
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>

#include "evovox/materials/atomic_file.h"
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

// The whole token as an integer, or nothing.
std::optional<std::int64_t> parse_integer(const std::string& token) {
  std::int64_t n = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), n);
  if (error != std::errc() || end != token.data() + token.size()) return std::nullopt;
  return n;
}

// More corners than any polygon of a real mesh: a count above it is a damaged file.
constexpr std::int64_t kMaxFaceCorners = 1024;

// The header of an OFF or PLY file, checked before CGAL's reader sees it: the readers trust
// the element counts (allocating a billion vertices for a 100-byte file) and CGAL's PLY reader
// crashes on a property declared before any element. Each vertex or face takes at least two
// bytes of the file, which bounds every honest count.
void check_header(const std::filesystem::path& path, const std::string& ext, std::uintmax_t file_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open for reading");
  const auto bad = [&](const std::string& why) { return InputError(path.string() + ": " + why); };
  const auto count = [&](const std::string& token, const std::string& what) {
    const std::int64_t n = parse_integer(token).value_or(-1);
    if (n < 0) throw bad(what + " = '" + token + "' is not a count (an integer >= 0)");
    if (static_cast<std::uintmax_t>(n) > file_bytes / 2) {
      throw bad(what + " = " + token + ", more than a file of " + std::to_string(file_bytes) + " bytes can hold");
    }
    return n;
  };
  std::string line;
  if (ext == ".off") {
    // "OFF" (or COFF, NOFF, ...) then, after comments, "vertices faces edges".
    std::vector<std::string> tokens;
    bool keyword = false;
    for (int lines = 0; tokens.size() < 3 && lines < 1000 && std::getline(in, line); ++lines) {
      line = line.substr(0, line.find('#'));
      std::istringstream words(line);
      std::string word;
      while (words >> word) {
        if (!keyword) {
          keyword = true;
          if (word.size() >= 3 && word.compare(word.size() - 3, 3, "OFF") == 0) continue;
        }
        tokens.push_back(word);
        if (tokens.size() == 3) break;
      }
    }
    // Binary OFF: the counts and faces are binary words, left to the reader (whose exceptions
    // become messages).
    if (!tokens.empty() && tokens[0] == "BINARY") return;
    if (tokens.size() < 2) throw bad("not an OFF file (no 'vertices faces edges' line)");
    const std::int64_t vertices = count(tokens[0], "vertex count");
    const std::int64_t faces = count(tokens[1], "face count");
    // Each face line starts with its corner count, which the reader allocates: check it too.
    // (The counts line may carry on with the first vertex: skip whole lines, as the reader does.)
    std::int64_t skipped = 0;
    while (skipped < vertices && std::getline(in, line)) {
      const auto first = line.find_first_not_of(" \t\r");
      if (first != std::string::npos && line[first] != '#') ++skipped;
    }
    for (std::int64_t f = 0; f < faces && std::getline(in, line);) {
      std::istringstream words(line.substr(0, line.find('#')));
      std::string corners;
      if (!(words >> corners)) continue;
      ++f;
      const std::int64_t n = parse_integer(corners).value_or(-1);
      if (n < 3 || n > kMaxFaceCorners) {
        throw bad("face " + std::to_string(f) + " has '" + corners + "' corners (allowed: 3 to " + std::to_string(kMaxFaceCorners) + ")");
      }
    }
    return;
  }
  // PLY: "ply", "format ...", then element / property / comment lines up to end_header.
  if (!std::getline(in, line) || line.substr(0, 3) != "ply") throw bad("not a PLY file (the first line must be 'ply')");
  bool format = false, element = false;
  for (int lines = 0; std::getline(in, line); ++lines) {
    if (lines > 10000) throw bad("PLY header without 'end_header' in its first 10000 lines");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    if (!(words >> word) || word == "comment" || word == "obj_info") continue;
    if (word == "end_header") {
      if (!format) throw bad("PLY header without a 'format' line");
      if (!element) throw bad("PLY header declares no element");
      return;
    }
    if (word == "format") {
      std::string kind;
      words >> kind;
      if (kind != "ascii" && kind != "binary_little_endian" && kind != "binary_big_endian") {
        throw bad("PLY format '" + kind + "' (allowed: ascii, binary_little_endian, binary_big_endian)");
      }
      format = true;
    } else if (word == "element") {
      std::string name, n;
      words >> name >> n;
      count(n, "PLY element '" + name + "' count");
      element = true;
    } else if (word == "property") {
      if (!element) throw bad("PLY header has a 'property' line before any 'element' line");
    } else {
      throw bad("PLY header line '" + line + "' is not format, element, property or comment");
    }
  }
  throw bad("PLY header ends without 'end_header'");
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
  check_input_file(path);
  const std::uintmax_t file_bytes = std::filesystem::file_size(path);
  if (ext == ".off" || ext == ".ply") check_header(path, ext, file_bytes);
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  bool read = false;
  try {
    read = CGAL::IO::read_polygon_soup(path.string(), points, polygons);
  } catch (const std::exception& e) {  // a count the checks above cannot see (binary files)
    throw InputError(path.string() + ": cannot read a triangle mesh from this file (" + e.what() + ")");
  }
  // Before any conversion: CGAL trusts indices (an OBJ face may name a vertex that does not
  // exist, or a negative relative one), and exact predicates raise SIGFPE on an infinity.
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      polygons.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw InputError(path.string() + ": more than 2^31 vertices or faces");
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Point& p = points[k];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) {
      throw InputError(path.string() + ": vertex " + std::to_string(k + 1) + " has a coordinate that is not a finite number");
    }
  }
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    const auto& polygon = polygons[f];
    if (polygon.size() < 3) {
      throw InputError(path.string() + ": face " + std::to_string(f + 1) + " has fewer than three corners");
    }
    for (std::size_t v : polygon) {
      if (v >= points.size()) {
        throw InputError(path.string() + ": face " + std::to_string(f + 1) + " names a vertex outside the file's " +
                         std::to_string(points.size()) + " vertices");
      }
    }
  }
  // After the checks above, which name a bad index or coordinate even where the reader gave up.
  if (!read || polygons.empty()) {
    throw InputError(path.string() + ": cannot read a triangle mesh from this file (unreadable or empty)");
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
