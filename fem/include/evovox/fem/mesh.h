#pragma once
// Structured finite-element meshes built from a voxel layout: every occupied voxel becomes
// refinement^d elements, nodes are shared between neighbours.

#include <array>
#include <cstddef>
#include <vector>

#include "evovox/fem/element.h"
#include "evovox/materials/voxel_layout.h"

namespace evovox::fem {

enum class ElementOrder { kLinear, kQuadratic };

struct MeshOptions {
  // Quadratic serendipity elements (Q8/H20) are the default: linear ones lock in bending and
  // need far finer meshes for the same frequency accuracy.
  ElementOrder order = ElementOrder::kQuadratic;
  // Elements per voxel edge (k x k or k x k x k per voxel), for mesh-convergence studies.
  int refinement = 1;
  // Used only for 2-D layouts (nz == 1). Plane stress models a plate one voxel thick.
  PlaneModel plane_model = PlaneModel::kPlaneStress;

  bool IsValid(std::string* error) const;
};

struct Mesh {
  ElementType element_type = ElementType::kQ8;
  PlaneModel plane_model = PlaneModel::kPlaneStress;
  int dimension = 2;
  double element_size_m = 0.0;  // edge length of every element
  double thickness_m = 0.0;     // 2-D out-of-plane thickness (one voxel edge); 0 in 3-D
  GridSize voxel_grid;          // the layout grid the mesh came from
  double voxel_size_m = 0.0;
  int refinement = 1;

  std::vector<std::array<double, 3>> node_positions_m;
  // Node positions on a lattice of half an element edge: position = lattice * element_size / 2.
  std::vector<std::array<int, 3>> node_lattice;
  // nodes_per_element() node ids per element, in the local order of element.h.
  std::vector<int> connectivity;
  // The linear voxel index (VoxelLayout::linear_index) each element belongs to.
  std::vector<std::size_t> element_voxel;

  int nodes_per_element() const { return fem::nodes_per_element(element_type); }
  std::size_t element_count() const { return element_voxel.size(); }
  std::size_t node_count() const { return node_positions_m.size(); }
  std::size_t dof_count() const { return node_count() * static_cast<std::size_t>(dimension); }
  const int* element_nodes(std::size_t element) const {
    return connectivity.data() + element * static_cast<std::size_t>(nodes_per_element());
  }
};

// Throws InputError when the layout has no occupied voxel or the options are invalid.
Mesh build_mesh(const VoxelLayout& envelope, const MeshOptions& options = {});

// The node nearest to `position_m` (mesh frame); ties go to the lower node index.
std::size_t nearest_node(const Mesh& mesh, const std::array<double, 3>& position_m);

}  // namespace evovox::fem
