#pragma once
// Which nodes are clamped (all displacement components fixed to zero).

#include <array>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "evovox/fem/mesh.h"

namespace evovox::fem {

// The six bounding faces of the voxel grid.
enum class GridFace { kXMin, kXMax, kYMin, kYMax, kZMin, kZMax };

std::string_view to_string(GridFace face);
// Accepts "x-min", "xmin", "x-max", ...; throws InputError naming `field` otherwise.
GridFace parse_grid_face(const std::string& text, const std::string& field);

struct BoundaryConditions {
  // Every node of the mesh lying on one of these grid faces is clamped. The seed's cantilever
  // is clamped at x-min.
  std::vector<GridFace> clamped_faces{GridFace::kXMin};
  // Optionally, further nodes chosen by position (metres); clamped when it returns true.
  std::function<bool(const std::array<double, 3>& position_m)> clamp_node_if;
  // For messages about clamp_node_if: what the user wrote ("--clamp box:..."), and where the
  // origin of its coordinates lies in the mesh's frame (an --envelope mesh's own frame), so a
  // region that misses the part is reported with the mesh's extent in the user's coordinates.
  std::string clamp_region_name = "the clamp region";
  std::array<double, 3> clamp_region_origin_m{0.0, 0.0, 0.0};

  // No constraint at all: the structure's rigid-body modes have zero frequency.
  static BoundaryConditions free_free() { return BoundaryConditions{{}, {}}; }
};

// One flag per mesh node. Throws InputError when a face is meaningless for the mesh (z faces in
// 2-D) or a named face touches no node of the mesh.
std::vector<char> clamped_nodes(const Mesh& mesh, const BoundaryConditions& conditions);

}  // namespace evovox::fem
