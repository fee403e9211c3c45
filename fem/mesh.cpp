#include "evovox/fem/mesh.h"

#include <limits>
#include <string>

#include "evovox/materials/input_error.h"

namespace evovox::fem {

bool MeshOptions::IsValid(std::string* error) const {
  if (refinement < 1 || refinement > 16) {
    if (error) *error = "refinement = " + std::to_string(refinement) + " is outside the allowed range 1..16";
    return false;
  }
  return true;
}

Mesh build_mesh(const VoxelLayout& envelope, const MeshOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("mesh options: " + error);
  if (envelope.occupied_count() == 0) throw InputError("layout: no voxel is occupied, there is nothing to mesh");

  const GridSize grid = envelope.size();
  const bool two_d = envelope.is_2d();
  const int k = options.refinement;
  Mesh mesh;
  mesh.dimension = two_d ? 2 : 3;
  mesh.element_type = two_d ? (options.order == ElementOrder::kQuadratic ? ElementType::kQ8 : ElementType::kQ4)
                            : (options.order == ElementOrder::kQuadratic ? ElementType::kH20 : ElementType::kH8);
  mesh.plane_model = options.plane_model;
  mesh.voxel_grid = grid;
  mesh.voxel_size_m = envelope.voxel_size_m();
  mesh.refinement = k;
  mesh.element_size_m = envelope.voxel_size_m() / k;
  mesh.thickness_m = two_d ? envelope.voxel_size_m() : 0.0;

  // Lattice of half element edges: corner nodes sit on even coordinates, mid-edge nodes have one
  // odd coordinate.
  const long lx = 2L * grid.nx * k + 1;
  const long ly = 2L * grid.ny * k + 1;
  const long lz = two_d ? 1 : 2L * grid.nz * k + 1;
  std::vector<int> lattice_node(static_cast<std::size_t>(lx * ly * lz), -1);
  auto lattice_index = [&](long x, long y, long z) { return static_cast<std::size_t>(x + lx * (y + ly * z)); };

  const auto local = natural_node_coordinates(mesh.element_type);
  const int npe = static_cast<int>(local.size());
  const int kz = two_d ? 1 : k;
  // First pass: elements and which lattice points they use (marked with 0).
  std::vector<std::array<long, 3>> element_origin;
  for (int z = 0; z < grid.nz; ++z)
    for (int y = 0; y < grid.ny; ++y)
      for (int x = 0; x < grid.nx; ++x) {
        if (envelope.at(x, y, z) == kEmptyVoxel) continue;
        for (int sz = 0; sz < kz; ++sz)
          for (int sy = 0; sy < k; ++sy)
            for (int sx = 0; sx < k; ++sx) {
              const std::array<long, 3> origin{2L * (x * k + sx) + 1, 2L * (y * k + sy) + 1,
                                               two_d ? 0L : 2L * (z * k + sz) + 1};
              element_origin.push_back(origin);
              mesh.element_voxel.push_back(envelope.linear_index(x, y, z));
              for (const auto& c : local) {
                lattice_node[lattice_index(origin[0] + c[0], origin[1] + c[1], origin[2] + c[2])] = 0;
              }
            }
      }
  // Second pass: number used lattice points in lexicographic order (x fastest), for a
  // deterministic numbering that does not depend on element order.
  const double half = mesh.element_size_m / 2.0;
  int next = 0;
  for (long z = 0; z < lz; ++z)
    for (long y = 0; y < ly; ++y)
      for (long x = 0; x < lx; ++x) {
        int& id = lattice_node[lattice_index(x, y, z)];
        if (id < 0) continue;
        id = next++;
        mesh.node_lattice.push_back({static_cast<int>(x), static_cast<int>(y), static_cast<int>(z)});
        mesh.node_positions_m.push_back({x * half, y * half, z * half});
      }
  mesh.connectivity.reserve(element_origin.size() * static_cast<std::size_t>(npe));
  for (const auto& origin : element_origin) {
    for (const auto& c : local) {
      mesh.connectivity.push_back(lattice_node[lattice_index(origin[0] + c[0], origin[1] + c[1], origin[2] + c[2])]);
    }
  }
  return mesh;
}

std::size_t nearest_node(const Mesh& mesh, const std::array<double, 3>& position_m) {
  std::size_t best = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t n = 0; n < mesh.node_count(); ++n) {
    const auto& p = mesh.node_positions_m[n];
    const double d = (p[0] - position_m[0]) * (p[0] - position_m[0]) + (p[1] - position_m[1]) * (p[1] - position_m[1]) +
                     (p[2] - position_m[2]) * (p[2] - position_m[2]);
    if (d < best_distance) best = n, best_distance = d;
  }
  return best;
}

}  // namespace evovox::fem
