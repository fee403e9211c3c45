#include "evovox/geometry/picture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>

#include <cairo.h>

#include "evovox/materials/input_error.h"

namespace evovox::geometry {

bool PictureOptions::IsValid(std::string* error) const {
  if (pixels_per_voxel < 1 || pixels_per_voxel > 200) {
    if (error) *error = "pixels_per_voxel must lie in 1..200 (got " + std::to_string(pixels_per_voxel) + ")";
    return false;
  }
  if (!(deformation_fraction > 0.0) || deformation_fraction > 1.0) {
    if (error) *error = "deformation_fraction must lie in (0, 1] (got " + std::to_string(deformation_fraction) + ")";
    return false;
  }
  return true;
}

namespace {

using Vec3 = std::array<double, 3>;
using Vec2 = std::array<double, 2>;

struct Colour {
  double r = 0, g = 0, b = 0;
};

Colour colour_of(const Rgb& c, double shade = 1.0) {
  return {shade * c.r / 255.0, shade * c.g / 255.0, shade * c.b / 255.0};
}

struct Polygon {
  std::vector<Vec2> points;  // screen units (voxel edges), y up
  Colour fill;
  bool outline = false;
  double depth = 0.0;  // larger is nearer the viewer
};

// Isometric view from (1, 1, 1): x to the lower right, y to the lower left, z up.
const Vec3 kRight{1.0 / std::sqrt(2.0), -1.0 / std::sqrt(2.0), 0.0};
const Vec3 kUp{-1.0 / std::sqrt(6.0), -1.0 / std::sqrt(6.0), 2.0 / std::sqrt(6.0)};
const Vec3 kTowardsViewer{1.0 / std::sqrt(3.0), 1.0 / std::sqrt(3.0), 1.0 / std::sqrt(3.0)};

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec2 isometric(const Vec3& p) { return {dot(p, kRight), dot(p, kUp)}; }

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 minus(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

// Draws polygons (already in painting order) into a PNG, scaled so one screen unit is `scale`
// pixels, with an optional caption band on top.
struct Label {
  Vec2 at;  // screen units, the text's lower left
  std::string text;
};

void render_png(const std::vector<Polygon>& polygons, double scale, const std::string& caption, bool antialias,
                const std::filesystem::path& path, const std::vector<Label>& labels = {}) {
  double lo_x = std::numeric_limits<double>::infinity(), lo_y = lo_x;
  double hi_x = -lo_x, hi_y = -lo_x;
  for (const Polygon& p : polygons)
    for (const Vec2& q : p.points) {
      lo_x = std::min(lo_x, q[0]);
      hi_x = std::max(hi_x, q[0]);
      lo_y = std::min(lo_y, q[1]);
      hi_y = std::max(hi_y, q[1]);
    }
  if (polygons.empty()) lo_x = lo_y = hi_x = hi_y = 0.0;
  // Drawn (antialiased) pictures of small structures are enlarged to a readable width; block
  // pictures keep exactly `scale` pixels per voxel.
  constexpr double kMinimumDrawnWidthPx = 480.0;
  if (antialias && hi_x > lo_x) scale = std::max(scale, kMinimumDrawnWidthPx / (hi_x - lo_x));
  const int margin = antialias ? 8 : 0;
  const int caption_height = caption.empty() ? 0 : 24;
  const int width = std::max(1, static_cast<int>(std::ceil((hi_x - lo_x) * scale - 1e-9)) + 2 * margin);
  const int height = std::max(1, static_cast<int>(std::ceil((hi_y - lo_y) * scale - 1e-9)) + 2 * margin + caption_height);
  if (static_cast<double>(width) * height > 1e8) throw InputError(path.string() + ": the picture would be too large");

  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
  cairo_t* cr = cairo_create(surface);
  cairo_set_antialias(cr, antialias ? CAIRO_ANTIALIAS_DEFAULT : CAIRO_ANTIALIAS_NONE);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const auto to_pixels = [&](const Vec2& q) {
    return std::array<double, 2>{margin + (q[0] - lo_x) * scale, caption_height + margin + (hi_y - q[1]) * scale};
  };
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const Polygon& p : polygons) {
    if (p.points.empty()) continue;
    const auto first = to_pixels(p.points.front());
    cairo_move_to(cr, first[0], first[1]);
    for (std::size_t i = 1; i < p.points.size(); ++i) {
      const auto q = to_pixels(p.points[i]);
      cairo_line_to(cr, q[0], q[1]);
    }
    cairo_close_path(cr);
    cairo_set_source_rgb(cr, p.fill.r, p.fill.g, p.fill.b);
    if (p.outline) {
      cairo_fill_preserve(cr);
      cairo_set_source_rgba(cr, 0.15, 0.15, 0.15, 0.6);
      cairo_set_line_width(cr, 0.6);
      cairo_stroke(cr);
    } else {
      cairo_fill(cr);
    }
  }
  for (const Label& label : labels) {
    const auto q = to_pixels(label.at);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 13);
    cairo_move_to(cr, q[0], q[1]);
    cairo_show_text(cr, label.text.c_str());
  }
  if (!caption.empty()) {
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 14);
    cairo_move_to(cr, 6, 17);
    cairo_show_text(cr, caption.c_str());
  }
  cairo_destroy(cr);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  const cairo_status_t status = cairo_surface_write_to_png(surface, tmp.c_str());
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw InputError(path.string() + ": cannot write the PNG (" + cairo_status_to_string(status) + ")");
  }
  std::filesystem::rename(tmp, path);
}

void check_options(const PictureOptions& options, const std::filesystem::path& path) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError(path.string() + ": picture options: " + error);
}

// Outer faces of the occupied voxels that face the isometric viewer, with their corners given by
// `corner` (voxel-unit positions, possibly displaced), shaded by direction, far ones first.
template <typename CornerPosition>
std::vector<Polygon> isometric_faces(const VoxelLayout& layout, std::span<const MaterialIndex> materials,
                                     const MaterialLibrary& library, CornerPosition corner) {
  const GridSize g = layout.size();
  const auto occupied = [&](int x, int y, int z) {
    return layout.contains(x, y, z) && materials[layout.linear_index(x, y, z)] != kEmptyVoxel;
  };
  // Corners of the face on side `sign` of `axis`, counter-clockwise seen from outside.
  static constexpr std::array<std::array<int, 2>, 4> kSquare{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
  std::vector<Polygon> faces;
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        if (!occupied(x, y, z)) continue;
        const Rgb base = library.at(materials[layout.linear_index(x, y, z)]).color;
        for (int axis = 0; axis < 3; ++axis)
          for (int sign : {-1, 1}) {
            std::array<int, 3> n{x, y, z};
            n[static_cast<std::size_t>(axis)] += sign;
            if (occupied(n[0], n[1], n[2])) continue;
            const std::size_t u = static_cast<std::size_t>((axis + 1) % 3);
            const std::size_t v = static_cast<std::size_t>((axis + 2) % 3);
            std::array<Vec3, 4> p{};
            for (std::size_t c = 0; c < 4; ++c) {
              std::array<int, 3> q{x, y, z};
              if (sign > 0) q[static_cast<std::size_t>(axis)] += 1;
              const std::size_t k = sign > 0 ? c : 3 - c;  // reverse the winding on the - side
              q[u] += kSquare[k][0];
              q[v] += kSquare[k][1];
              p[c] = corner(q);
            }
            const Vec3 normal = cross(minus(p[1], p[0]), minus(p[3], p[0]));
            if (dot(normal, kTowardsViewer) <= 0.0) continue;  // faces away from the viewer
            static constexpr std::array<double, 3> kShade{0.78, 0.62, 1.0};
            Polygon poly;
            poly.fill = colour_of(base, kShade[static_cast<std::size_t>(axis)]);
            poly.outline = true;
            Vec3 centre{0, 0, 0};
            for (const Vec3& q : p) {
              poly.points.push_back(isometric(q));
              for (std::size_t k = 0; k < 3; ++k) centre[k] += q[k] / 4.0;
            }
            poly.depth = dot(centre, kTowardsViewer);
            faces.push_back(std::move(poly));
          }
      }
  std::stable_sort(faces.begin(), faces.end(), [](const Polygon& a, const Polygon& b) { return a.depth < b.depth; });
  return faces;
}

std::string frequency_text(double hz) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", hz);
  return buffer;
}

}  // namespace

void write_layout_png(const VoxelLayout& layout, const MaterialLibrary& library, const std::filesystem::path& path,
                      const PictureOptions& options) {
  check_options(options, path);
  const GridSize g = layout.size();
  if (layout.max_material_index() > library.size()) {
    throw InputError(path.string() + ": the layout uses material " + std::to_string(layout.max_material_index()) +
                     " but library '" + library.name() + "' has " + std::to_string(library.size()));
  }
  std::vector<Polygon> polygons;
  if (g.nz == 1) {
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const MaterialIndex m = layout.at(x, y, 0);
        Polygon p;
        p.fill = m == kEmptyVoxel ? Colour{220 / 255.0, 220 / 255.0, 220 / 255.0} : colour_of(library.at(m).color);
        p.points = {{double(x), double(y)}, {x + 1.0, double(y)}, {x + 1.0, y + 1.0}, {double(x), y + 1.0}};
        polygons.push_back(std::move(p));
      }
    render_png(polygons, options.pixels_per_voxel, "", false, path);
    return;
  }
  polygons = isometric_faces(layout, layout.materials(), library, [](const std::array<int, 3>& q) {
    return Vec3{double(q[0]), double(q[1]), double(q[2])};
  });
  render_png(polygons, options.pixels_per_voxel, "", true, path);
}

void write_layout_frames_png(const std::vector<VoxelLayout>& frames, const std::vector<std::string>& captions,
                             const MaterialLibrary& library, int columns, const std::filesystem::path& path,
                             const PictureOptions& options) {
  check_options(options, path);
  if (frames.empty() || captions.size() != frames.size() || columns < 1) {
    throw InputError(path.string() + ": a frame picture needs frames, one caption each and at least one column");
  }
  // Every frame drawn as write_layout_png draws it, in a grid of cells as large as the largest.
  std::vector<std::vector<Polygon>> drawn;
  double cell_w = 0.0, cell_h = 0.0;
  std::vector<std::array<double, 4>> bounds;  // lo x, lo y, hi x, hi y
  for (const VoxelLayout& frame : frames) {
    if (frame.max_material_index() > library.size()) {
      throw InputError(path.string() + ": a frame uses material " + std::to_string(frame.max_material_index()) +
                       " but library '" + library.name() + "' has " + std::to_string(library.size()));
    }
    drawn.push_back(isometric_faces(frame, frame.materials(), library, [](const std::array<int, 3>& q) {
      return Vec3{double(q[0]), double(q[1]), double(q[2])};
    }));
    std::array<double, 4> b{0.0, 0.0, 0.0, 0.0};
    bool first = true;
    for (const Polygon& p : drawn.back())
      for (const Vec2& q : p.points) {
        if (first) b = {q[0], q[1], q[0], q[1]};
        first = false;
        b = {std::min(b[0], q[0]), std::min(b[1], q[1]), std::max(b[2], q[0]), std::max(b[3], q[1])};
      }
    bounds.push_back(b);
    cell_w = std::max(cell_w, b[2] - b[0]);
    cell_h = std::max(cell_h, b[3] - b[1]);
  }
  const double gap = 1.0, caption_band = 1.6;  // voxel lengths
  std::vector<Polygon> polygons;
  std::vector<Label> labels;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const double col = static_cast<double>(f % static_cast<std::size_t>(columns));
    const double row = static_cast<double>(f / static_cast<std::size_t>(columns));
    const double ox = col * (cell_w + gap) - bounds[f][0];
    const double oy = -row * (cell_h + gap + caption_band) - bounds[f][1];
    for (Polygon p : drawn[f]) {
      for (Vec2& q : p.points) q = {q[0] + ox, q[1] + oy};
      polygons.push_back(std::move(p));
    }
    labels.push_back({{col * (cell_w + gap), -row * (cell_h + gap + caption_band) + cell_h + 0.4}, captions[f]});
  }
  // The labels need their band inside the picture: an invisible corner above the top row.
  Polygon corner;
  corner.fill = {1.0, 1.0, 1.0};
  corner.points = {{0.0, cell_h + caption_band}, {0.0, cell_h + caption_band}, {0.0, cell_h + caption_band}};
  polygons.insert(polygons.begin(), corner);
  render_png(polygons, options.pixels_per_voxel, "", true, path, labels);
}

void write_fraction_png(const VoxelLayout& envelope, std::span<const double> fractions, const Rgb& from, const Rgb& to,
                        const std::filesystem::path& path, const PictureOptions& options) {
  check_options(options, path);
  const GridSize g = envelope.size();
  if (fractions.size() != g.count()) {
    throw InputError(path.string() + ": " + std::to_string(fractions.size()) + " fractions for a grid of " +
                     std::to_string(g.count()) + " voxels");
  }
  const Colour a = colour_of(from), b = colour_of(to);
  std::vector<Polygon> polygons;
  for (int z = 0; z < g.nz; ++z) {
    const double offset = z * (g.nx + 1.0);  // layers side by side, one voxel apart
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const std::size_t index = envelope.linear_index(x, y, z);
        Polygon p;
        if (envelope.materials()[index] == kEmptyVoxel) {
          p.fill = Colour{220 / 255.0, 220 / 255.0, 220 / 255.0};
        } else {
          const double t = std::clamp(fractions[index], 0.0, 1.0);
          p.fill = Colour{a.r + t * (b.r - a.r), a.g + t * (b.g - a.g), a.b + t * (b.b - a.b)};
        }
        p.points = {{offset + x, double(y)}, {offset + x + 1.0, double(y)}, {offset + x + 1.0, y + 1.0}, {offset + x, y + 1.0}};
        polygons.push_back(std::move(p));
      }
  }
  render_png(polygons, options.pixels_per_voxel, "", false, path);
}

void write_mode_shape_png(const fem::Mesh& mesh, std::span<const MaterialIndex> voxel_materials,
                          const MaterialLibrary& library, const fem::ModalResult& modes, int mode,
                          const std::filesystem::path& path, const PictureOptions& options) {
  check_options(options, path);
  if (mode < 0 || static_cast<std::size_t>(mode) >= modes.frequencies_hz.size() ||
      modes.mode_shapes.cols() <= mode) {
    throw InputError(path.string() + ": mode " + std::to_string(mode + 1) + " does not exist (" +
                     std::to_string(modes.frequencies_hz.size()) + " modes)");
  }
  if (voxel_materials.size() != mesh.voxel_grid.count()) {
    throw InputError(path.string() + ": the layout does not match the mesh's voxel grid");
  }
  const std::size_t dim = static_cast<std::size_t>(mesh.dimension);
  const double h = mesh.voxel_size_m;
  const auto displacement = [&](std::size_t node) {
    Vec3 u{0, 0, 0};
    for (std::size_t k = 0; k < dim; ++k) {
      u[k] = modes.mode_shapes(static_cast<Eigen::Index>(node * dim + k), mode) / h;  // voxel units
    }
    return u;
  };
  double largest = 0.0;
  for (std::size_t n = 0; n < mesh.node_count(); ++n) {
    const Vec3 u = displacement(n);
    largest = std::max(largest, std::sqrt(dot(u, u)));
  }
  const GridSize g = mesh.voxel_grid;
  const double longest = std::max({g.nx, g.ny, g.nz});
  const double amplify = largest > 0.0 ? options.deformation_fraction * longest / largest : 0.0;
  const auto deformed = [&](std::size_t node) {
    const Vec3 u = displacement(node);
    const auto& p = mesh.node_positions_m[node];
    return Vec3{p[0] / h + amplify * u[0], p[1] / h + amplify * u[1], p[2] / h + amplify * u[2]};
  };

  std::vector<Polygon> polygons;
  if (dim == 2) {
    // The boundary nodes of each element in order around it (mid-edge nodes between corners).
    std::vector<int> ring;
    if (mesh.element_type == fem::ElementType::kQ8) {
      ring = {0, 4, 1, 5, 2, 6, 3, 7};
    } else {
      ring = {0, 1, 2, 3};
    }
    for (std::size_t e = 0; e < mesh.element_count(); ++e) {  // the undeformed structure, grey
      Polygon p;
      p.fill = {0.88, 0.88, 0.88};
      for (int a : ring) {
        const auto& q = mesh.node_positions_m[static_cast<std::size_t>(mesh.element_nodes(e)[a])];
        p.points.push_back({q[0] / h, q[1] / h});
      }
      polygons.push_back(std::move(p));
    }
    for (std::size_t e = 0; e < mesh.element_count(); ++e) {
      Polygon p;
      p.fill = colour_of(library.at(voxel_materials[mesh.element_voxel[e]]).color);
      p.outline = true;
      for (int a : ring) {
        const Vec3 q = deformed(static_cast<std::size_t>(mesh.element_nodes(e)[a]));
        p.points.push_back({q[0], q[1]});
      }
      polygons.push_back(std::move(p));
    }
  } else {
    // Voxel corners are mesh nodes on the lattice of half element edges.
    const int step = 2 * mesh.refinement;
    const int lx = step * g.nx + 1, ly = step * g.ny + 1;
    std::unordered_map<long, std::size_t> node_at;
    for (std::size_t n = 0; n < mesh.node_count(); ++n) {
      const auto& l = mesh.node_lattice[n];
      node_at[(static_cast<long>(l[2]) * ly + l[1]) * lx + l[0]] = n;
    }
    VoxelLayout layout(g, h, std::vector<MaterialIndex>(voxel_materials.begin(), voxel_materials.end()));
    polygons = isometric_faces(layout, voxel_materials, library, [&](const std::array<int, 3>& q) {
      const long key = (static_cast<long>(q[2] * step) * ly + q[1] * step) * lx + q[0] * step;
      const auto found = node_at.find(key);
      return found == node_at.end() ? Vec3{double(q[0]), double(q[1]), double(q[2])} : deformed(found->second);
    });
  }
  const std::string caption =
      "mode " + std::to_string(mode + 1) + ": " + frequency_text(modes.frequencies_hz[static_cast<std::size_t>(mode)]) + " Hz";
  render_png(polygons, options.pixels_per_voxel, caption, true, path);
}

std::vector<std::filesystem::path> write_mode_shape_pngs(const fem::Mesh& mesh, std::span<const MaterialIndex> voxel_materials,
                                                         const MaterialLibrary& library, const fem::ModalResult& modes,
                                                         const std::filesystem::path& directory,
                                                         const PictureOptions& options) {
  std::vector<std::filesystem::path> written;
  for (std::size_t m = 0; m < modes.frequencies_hz.size(); ++m) {
    char name[96];
    std::snprintf(name, sizeof name, "mode_%02zu_%.1fHz.png", m + 1, modes.frequencies_hz[m]);
    written.push_back(directory / name);
    write_mode_shape_png(mesh, voxel_materials, library, modes, static_cast<int>(m), written.back(), options);
  }
  return written;
}

}  // namespace evovox::geometry
