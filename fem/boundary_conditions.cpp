#include "evovox/fem/boundary_conditions.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <limits>

#include "evovox/materials/input_error.h"

namespace evovox::fem {

std::string_view to_string(GridFace face) {
  switch (face) {
    case GridFace::kXMin: return "x-min";
    case GridFace::kXMax: return "x-max";
    case GridFace::kYMin: return "y-min";
    case GridFace::kYMax: return "y-max";
    case GridFace::kZMin: return "z-min";
    case GridFace::kZMax: return "z-max";
  }
  return "?";
}

GridFace parse_grid_face(const std::string& text, const std::string& field) {
  std::string key;
  for (char c : text) {
    if (c != '-' && c != '_') key += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  const std::pair<const char*, GridFace> names[] = {{"xmin", GridFace::kXMin}, {"xmax", GridFace::kXMax},
                                                     {"ymin", GridFace::kYMin}, {"ymax", GridFace::kYMax},
                                                     {"zmin", GridFace::kZMin}, {"zmax", GridFace::kZMax}};
  for (const auto& [name, face] : names) {
    if (key == name) return face;
  }
  // "x-min,x-max" reads naturally but commas separate a box's corners: say how to give several.
  const bool listed = text.find(',') != std::string::npos && text.rfind("box:", 0) != 0;
  throw InputError(field + " = '" + text + "' is not a grid face (allowed: x-min, x-max, y-min, y-max, z-min, z-max" +
                   (listed ? "; one face per " + field + ", repeated for several: " + field + " x-min " + field + " x-max"
                           : std::string()) +
                   ")");
}

std::vector<char> clamped_nodes(const Mesh& mesh, const BoundaryConditions& conditions) {
  std::vector<char> clamped(mesh.node_count(), 0);
  const int k = mesh.refinement;
  const int extent[3] = {2 * mesh.voxel_grid.nx * k, 2 * mesh.voxel_grid.ny * k, 2 * mesh.voxel_grid.nz * k};
  for (GridFace face : conditions.clamped_faces) {
    const int axis = static_cast<int>(face) / 2;
    const bool at_max = static_cast<int>(face) % 2 == 1;
    if (axis == 2 && mesh.dimension == 2) {
      throw InputError("clamp face '" + std::string(to_string(face)) +
                       "' does not exist on a 2-D layout (nz = 1); use x-min, x-max, y-min or y-max");
    }
    const int target = at_max ? extent[axis] : 0;
    std::size_t count = 0;
    for (std::size_t n = 0; n < mesh.node_count(); ++n) {
      if (mesh.node_lattice[n][static_cast<std::size_t>(axis)] == target) {
        clamped[n] = 1;
        ++count;
      }
    }
    if (count == 0) {
      throw InputError("clamp face '" + std::string(to_string(face)) +
                       "' touches no voxel of the layout (the envelope does not reach that grid face)");
    }
  }
  if (conditions.clamp_node_if) {
    std::size_t count = 0;
    for (std::size_t n = 0; n < mesh.node_count(); ++n) {
      if (conditions.clamp_node_if(mesh.node_positions_m[n])) {
        clamped[n] = 1;
        ++count;
      }
    }
    // A clamp region that misses the part would silently leave it free.
    if (count == 0) {
      std::array<double, 3> lo{}, hi{};
      for (std::size_t a = 0; a < 3; ++a) {
        lo[a] = std::numeric_limits<double>::infinity();
        hi[a] = -lo[a];
      }
      for (const auto& p : mesh.node_positions_m) {
        for (std::size_t a = 0; a < 3; ++a) {
          lo[a] = std::min(lo[a], p[a] + conditions.clamp_region_origin_m[a]);
          hi[a] = std::max(hi[a], p[a] + conditions.clamp_region_origin_m[a]);
        }
      }
      char extent[200];
      if (mesh.dimension == 2) {  // a 2-D region spans every z
        std::snprintf(extent, sizeof extent, "x %.6g..%.6g, y %.6g..%.6g m", lo[0], hi[0], lo[1], hi[1]);
      } else {
        std::snprintf(extent, sizeof extent, "x %.6g..%.6g, y %.6g..%.6g, z %.6g..%.6g m", lo[0], hi[0], lo[1], hi[1],
                      lo[2], hi[2]);
      }
      throw InputError(conditions.clamp_region_name + ": touches no node of the mesh, whose nodes span " + extent +
                       " (check its coordinates)");
    }
  }
  return clamped;
}

}  // namespace evovox::fem
