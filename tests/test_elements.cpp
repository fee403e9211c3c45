// Element shape functions and matrices, meshes and boundary conditions.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "evovox/fem/boundary_conditions.h"
#include "evovox/fem/element_matrices.h"
#include "evovox/fem/mesh.h"
#include "evovox/materials/input_error.h"

namespace evovox::fem {
namespace {

const ElementType kAllTypes[] = {ElementType::kQ4, ElementType::kQ8, ElementType::kH8, ElementType::kH20};

Material test_material() {
  Material m;
  m.name = "test";
  m.youngs_modulus_pa = 2e9;
  m.poisson_ratio = 0.3;
  m.density_kg_per_m3 = 1200.0;
  return m;
}

TEST(ShapeFunctions, KroneckerDeltaAtNodesAndPartitionOfUnity) {
  for (ElementType type : kAllTypes) {
    const auto nodes = natural_node_coordinates(type);
    std::array<double, kMaxElementNodes> N{};
    std::array<std::array<double, 3>, kMaxElementNodes> dN{};
    for (std::size_t a = 0; a < nodes.size(); ++a) {
      evaluate_shape_functions(type, {double(nodes[a][0]), double(nodes[a][1]), double(nodes[a][2])}, N, dN);
      for (std::size_t b = 0; b < nodes.size(); ++b) EXPECT_NEAR(N[b], a == b ? 1.0 : 0.0, 1e-14) << to_string(type);
    }
    const std::array<double, 3> point{0.3, -0.7, spatial_dimension(type) == 3 ? 0.2 : 0.0};
    evaluate_shape_functions(type, point, N, dN);
    double sum = 0.0;
    std::array<double, 3> derivative_sum{0, 0, 0};
    for (std::size_t a = 0; a < nodes.size(); ++a) {
      sum += N[a];
      for (int k = 0; k < 3; ++k) derivative_sum[k] += dN[a][k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-14) << to_string(type);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(derivative_sum[k], 0.0, 1e-14) << to_string(type);
  }
}

TEST(ShapeFunctions, DerivativesMatchFiniteDifferences) {
  for (ElementType type : kAllTypes) {
    const int n = nodes_per_element(type);
    std::array<double, kMaxElementNodes> N{}, Np{}, Nm{};
    std::array<std::array<double, 3>, kMaxElementNodes> dN{}, scratch{};
    const std::array<double, 3> point{0.21, -0.43, spatial_dimension(type) == 3 ? 0.37 : 0.0};
    evaluate_shape_functions(type, point, N, dN);
    const double h = 1e-6;
    for (int k = 0; k < spatial_dimension(type); ++k) {
      auto plus = point, minus = point;
      plus[k] += h;
      minus[k] -= h;
      evaluate_shape_functions(type, plus, Np, scratch);
      evaluate_shape_functions(type, minus, Nm, scratch);
      for (int a = 0; a < n; ++a) EXPECT_NEAR(dN[a][k], (Np[a] - Nm[a]) / (2 * h), 1e-8) << to_string(type);
    }
  }
}

TEST(ElementMatrices, MassSumsToElementMassAndStiffnessHasRigidNullSpace) {
  const Material material = test_material();
  const double h = 2e-3;
  for (ElementType type : kAllTypes) {
    const int d = spatial_dimension(type);
    const ElementMatrices em = cube_element_matrices(type, PlaneModel::kPlaneStress, h, h, material);
    const double volume = h * h * h;
    // Summing all entries counts the mass once per displacement component.
    EXPECT_NEAR(em.mass.sum(), d * material.density_kg_per_m3 * volume, 1e-12 * em.mass.sum()) << to_string(type);
    EXPECT_TRUE(em.stiffness.isApprox(em.stiffness.transpose(), 1e-14));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(em.stiffness);
    const Eigen::VectorXd values = eig.eigenvalues();
    const int rigid = d == 2 ? 3 : 6;
    for (int i = 0; i < rigid; ++i) EXPECT_LT(std::abs(values[i]), 1e-9 * values.maxCoeff()) << to_string(type);
    // Full integration: no spurious zero-energy (hourglass) modes.
    EXPECT_GT(values[rigid], 1e-6 * values.maxCoeff()) << to_string(type);
    // Consistent mass is positive definite (row-sum lumping of serendipity elements is not).
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> mass_eig(em.mass);
    EXPECT_GT(mass_eig.eigenvalues().minCoeff(), 0.0) << to_string(type);
  }
}

TEST(ElementMatrices, StiffnessScalesWithModulusAndSize) {
  Material a = test_material();
  Material b = a;
  b.youngs_modulus_pa *= 3.0;
  const ElementMatrices ka = cube_element_matrices(ElementType::kH20, PlaneModel::kPlaneStress, 1e-3, 0, a);
  const ElementMatrices kb = cube_element_matrices(ElementType::kH20, PlaneModel::kPlaneStress, 1e-3, 0, b);
  EXPECT_TRUE(kb.stiffness.isApprox(3.0 * ka.stiffness, 1e-13));
  const ElementMatrices kc = cube_element_matrices(ElementType::kH20, PlaneModel::kPlaneStress, 2e-3, 0, a);
  EXPECT_TRUE(kc.stiffness.isApprox(2.0 * ka.stiffness, 1e-13));  // K ~ E h in 3-D
  EXPECT_TRUE(kc.mass.isApprox(8.0 * ka.mass, 1e-13));            // M ~ rho h^3
}

TEST(Mesh, SeedBeamHas400ElementsAnd1301Nodes) {
  const Mesh mesh = build_mesh(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1}));
  EXPECT_EQ(mesh.element_type, ElementType::kQ8);
  EXPECT_EQ(mesh.element_count(), 400u);
  EXPECT_EQ(mesh.node_count(), 1301u);
  EXPECT_EQ(mesh.dof_count(), 2602u);
}

TEST(Mesh, NodeCountsForEveryFamilyAndRefinement) {
  const VoxelLayout beam({4, 2, 1}, 1e-3, MaterialIndex{1});
  EXPECT_EQ(build_mesh(beam, {ElementOrder::kLinear, 1}).node_count(), 15u);  // 5 x 3
  EXPECT_EQ(build_mesh(beam, {ElementOrder::kQuadratic, 2}).element_count(), 32u);
  // Q8 on an 8 x 4 element grid: 9*5 corners + 8*5 + 9*4 mid-edge nodes.
  EXPECT_EQ(build_mesh(beam, {ElementOrder::kQuadratic, 2}).node_count(), 45u + 40u + 36u);
  const VoxelLayout block({2, 2, 2}, 1e-3, MaterialIndex{1});
  EXPECT_EQ(build_mesh(block, {ElementOrder::kLinear, 1}).node_count(), 27u);
  // H20 on 2x2x2: 27 corners + 3 directions * 2 * 3 * 3 edges.
  EXPECT_EQ(build_mesh(block, {ElementOrder::kQuadratic, 1}).node_count(), 27u + 54u);
}

TEST(Mesh, EmptyVoxelsAreNotMeshedAndNeighboursShareNodes) {
  VoxelLayout l({3, 1, 1}, 1e-3, MaterialIndex{1});
  l.set(2, 0, 0, kEmptyVoxel);
  const Mesh mesh = build_mesh(l);
  EXPECT_EQ(mesh.element_count(), 2u);
  EXPECT_EQ(mesh.node_count(), 13u);  // two Q8 sharing an edge of 3 nodes
  EXPECT_THROW(build_mesh(VoxelLayout({3, 1, 1}, 1e-3, MaterialIndex{0})), InputError);
}

TEST(BoundaryConditions, ClampsFacesAndRejectsImpossibleOnes) {
  const Mesh mesh = build_mesh(VoxelLayout({40, 10, 1}, 1e-3, MaterialIndex{1}));
  const auto clamped = clamped_nodes(mesh, {});
  EXPECT_EQ(std::count(clamped.begin(), clamped.end(), 1), 21);  // 11 corners + 10 mid-edge at x = 0
  EXPECT_THROW(clamped_nodes(mesh, BoundaryConditions{{GridFace::kZMin}, {}}), InputError);
  EXPECT_EQ(parse_grid_face("X-Max", "--clamp"), GridFace::kXMax);
  EXPECT_THROW(parse_grid_face("left", "--clamp"), InputError);
  // A comma list is not a face; the message says how to clamp several.
  try {
    parse_grid_face("x-min,x-max", "--clamp");
    ADD_FAILURE() << "a list of faces was taken for one";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--clamp x-min --clamp x-max"), std::string::npos) << e.what();
  }

  VoxelLayout notch({4, 2, 1}, 1e-3, MaterialIndex{1});
  notch.set(3, 0, 0, kEmptyVoxel);
  notch.set(3, 1, 0, kEmptyVoxel);
  EXPECT_THROW(clamped_nodes(build_mesh(notch), BoundaryConditions{{GridFace::kXMax}, {}}), InputError);

  BoundaryConditions by_position = BoundaryConditions::free_free();
  by_position.clamp_node_if = [](const std::array<double, 3>& p) { return p[1] < 1e-9; };
  const auto bottom = clamped_nodes(mesh, by_position);
  EXPECT_EQ(std::count(bottom.begin(), bottom.end(), 1), 81);  // 41 corners + 40 mid-edge at y = 0
}

}  // namespace
}  // namespace evovox::fem
