#include "evovox/fem/boundary_conditions.h"

#include <algorithm>
#include <cctype>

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
  throw InputError(field + " = '" + text + "' is not a grid face (allowed: x-min, x-max, y-min, y-max, z-min, z-max)");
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
    if (count == 0) throw InputError("the clamp region touches no node of the mesh (check its coordinates)");
  }
  return clamped;
}

}  // namespace evovox::fem
