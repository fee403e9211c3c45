#pragma once
// Isoparametric element families on cubic voxels: shape functions in natural coordinates.
//
// Local node order follows CalculiX/Abaqus (CPS8, C3D20): corners counter-clockwise, then the
// mid-edge nodes, so that meshes export to ccx without renumbering.

#include <array>
#include <span>
#include <string_view>

namespace evovox::fem {

enum class ElementType {
  kQ4,   // 4-node bilinear quadrilateral (2-D)
  kQ8,   // 8-node serendipity quadrilateral (2-D)
  kH8,   // 8-node trilinear hexahedron (3-D)
  kH20,  // 20-node serendipity hexahedron (3-D)
};

// How a 2-D (nz == 1) model treats the out-of-plane direction.
enum class PlaneModel {
  kPlaneStress,  // thin plate: sigma_zz = 0, thickness one voxel edge
  kPlaneStrain,  // long prism: eps_zz = 0, per voxel-edge thickness
};

inline constexpr int kMaxElementNodes = 20;

int nodes_per_element(ElementType type);
int spatial_dimension(ElementType type);
bool is_quadratic(ElementType type);
std::string_view to_string(ElementType type);

// Natural coordinates of each local node, each component in {-1, 0, 1} (z is 0 for 2-D).
std::span<const std::array<int, 3>> natural_node_coordinates(ElementType type);

// Shape functions N[a] and derivatives dN[a][k] = dN_a / dxi_k at natural point `xi`.
void evaluate_shape_functions(ElementType type, const std::array<double, 3>& xi,
                              std::span<double> values, std::span<std::array<double, 3>> derivatives);

// Gauss-Legendre points and weights on [-1, 1]: n = 2 (linear) or 3 (quadratic, full rule).
struct GaussRule1d {
  std::array<double, 3> points{};
  std::array<double, 3> weights{};
  int count = 0;
};
GaussRule1d gauss_legendre(int count);

}  // namespace evovox::fem
