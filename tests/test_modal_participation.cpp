// Effective modal masses (fem/modal_participation.h) against beam and rod theory and against the
// laws they obey on any mesh: over all modes they add up to the mass; a free body's rigid modes
// carry all of it and its elastic modes none; totals are the integrals of density.
// The CalculiX comparison on identical meshes is in test_calculix.cpp.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "evovox/fem/modal_model.h"
#include "evovox/fem/modal_participation.h"
#include "support/dense_modes.h"
#include "support/layouts.h"

namespace evovox::fem {
namespace {

using test::two_densities;


Eigen::Index column(const ModalParticipation& p, RigidMotion motion) {
  for (std::size_t j = 0; j < p.motions.size(); ++j)
    if (p.motions[j] == motion) return static_cast<Eigen::Index>(j);
  ADD_FAILURE() << "no motion " << to_string(motion);
  return 0;
}

// Mass and moment of inertia about the origin's z axis of the occupied voxels, from the voxel
// volumes: the integrals r^T M r must reproduce (quadratic shape functions carry linear fields
// exactly and the mass matrices integrate exactly).
struct VoxelIntegrals {
  double mass_kg = 0.0;
  double inertia_z_kg_m2 = 0.0;
};
VoxelIntegrals voxel_integrals(const VoxelLayout& layout, const MaterialLibrary& library) {
  const double h = layout.voxel_size_m();
  const GridSize g = layout.size();
  const double depth = h;  // 2-D plates are one voxel thick
  // integral of x^2 over [a, a + h] is ((a + h)^3 - a^3) / 3
  const auto square_integral = [h](double a) { return (std::pow(a + h, 3) - std::pow(a, 3)) / 3.0; };
  VoxelIntegrals result;
  for (int z = 0; z < g.nz; ++z)
    for (int y = 0; y < g.ny; ++y)
      for (int x = 0; x < g.nx; ++x) {
        const MaterialIndex m = layout.at(x, y, z);
        if (m == kEmptyVoxel) continue;
        const double rho = library.at(m).density_kg_per_m3;
        result.mass_kg += rho * h * h * depth;
        result.inertia_z_kg_m2 += rho * depth * (square_integral(x * h) * h + square_integral(y * h) * h);
      }
  return result;
}

struct Case {
  const char* name;
  GridSize size;
  unsigned seed;
  bool clamped;
};

class Completeness : public ::testing::TestWithParam<Case> {};

// Over every mode, each motion's effective masses add up to its total (the modes are a complete
// M-orthonormal basis); for a free 2-D body the totals are the mass and moment of inertia.
TEST_P(Completeness, EffectiveMassesOfAllModesAddUpToTheTotals) {
  const Case c = GetParam();
  const VoxelLayout layout = test::random_layout(c.size, c.seed);
  const MaterialLibrary library = two_densities();
  const BoundaryConditions conditions = c.clamped ? BoundaryConditions{} : BoundaryConditions::free_free();
  ModalModel model(layout, library, {}, conditions);
  const ModalModel::Matrices matrices = model.assemble(layout.materials());
  const test::DenseModes all = test::dense_modes(model, matrices);
  ASSERT_TRUE(all.modes.ok());
  const ModalParticipation p =
      modal_participation(model.mesh(), matrices.mass, matrices.free_dof_of, all.modes.mode_shapes);
  ASSERT_EQ(p.effective_masses.rows(), static_cast<Eigen::Index>(model.free_dof_count()));
  const Eigen::VectorXd sums = p.effective_masses.colwise().sum().transpose();
  for (Eigen::Index j = 0; j < sums.size(); ++j) {
    EXPECT_NEAR(sums[j] / p.totals[j], 1.0, 1e-9) << c.name << " " << to_string(p.motions[static_cast<std::size_t>(j)]);
    EXPECT_GT(p.totals[j], 0.0);
  }
  EXPECT_TRUE(p.effective_masses.isApprox(p.participation_factors.array().square().matrix(), 1e-14));
  if (!c.clamped) {
    const VoxelIntegrals exact = voxel_integrals(layout, library);
    EXPECT_NEAR(p.totals[column(p, RigidMotion::kX)] / exact.mass_kg, 1.0, 1e-12) << c.name;
    EXPECT_NEAR(p.totals[column(p, RigidMotion::kY)] / exact.mass_kg, 1.0, 1e-12) << c.name;
    if (c.size.nz == 1) {
      EXPECT_NEAR(p.totals[column(p, RigidMotion::kRotationZ)] / exact.inertia_z_kg_m2, 1.0, 1e-12) << c.name;
    }
  } else {
    // Clamped nodes do not move with the base: the free part is lighter than the whole.
    EXPECT_LT(p.totals[column(p, RigidMotion::kX)], voxel_integrals(layout, library).mass_kg);
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, Completeness,
                         ::testing::Values(Case{"clamped_2d", {6, 3, 1}, 1, true}, Case{"free_2d", {5, 3, 1}, 2, false},
                                           Case{"clamped_3d", {3, 2, 2}, 3, true}, Case{"free_3d", {2, 2, 2}, 4, false},
                                           Case{"clamped_2d_b", {4, 4, 1}, 5, true}),
                         [](const auto& info) { return std::string(info.param.name); });

// A free body: its six (three in 2-D) rigid modes carry all of every motion's total, its elastic
// modes none of the translations (they are M-orthogonal to the rigid motions).
TEST(ModalParticipation, AFreeBodysRigidModesCarryAllOfItsMass) {
  for (const GridSize size : {GridSize{6, 3, 1}, GridSize{4, 3, 2}}) {
    const VoxelLayout layout = test::random_layout(size, 11);
    const MaterialLibrary library = two_densities();
    ModalModel model(layout, library, {}, BoundaryConditions::free_free(), ModalOptions{.mode_count = 12});
    const ModalResult modes = model.solve(layout);
    ASSERT_TRUE(modes.ok()) << modes.message;
    const ModalParticipation p = modal_participation(model, layout.materials(), modes);
    const Eigen::Index rigid = size.nz == 1 ? 3 : 6;
    for (Eigen::Index i = 0; i < rigid; ++i) ASSERT_TRUE(modes.rigid_body[static_cast<std::size_t>(i)]);
    for (Eigen::Index j = 0; j < p.totals.size(); ++j) {
      const double rigid_sum = p.effective_masses.col(j).head(rigid).sum();
      EXPECT_NEAR(rigid_sum / p.totals[j], 1.0, 1e-8) << to_string(p.motions[static_cast<std::size_t>(j)]);
      for (Eigen::Index i = rigid; i < p.effective_masses.rows(); ++i)
        EXPECT_LT(p.effective_masses(i, j), 1e-8 * p.totals[j]) << "elastic mode " << i + 1;
    }
  }
}

// Euler-Bernoulli cantilever: mode n's shape phi = cosh(bx) - cos(bx) - s (sinh(bx) - sin(bx)) with
// 1 + cos(bL) cosh(bL) = 0; its effective mass is (int phi)^2 / int phi^2 of a unit mass per length.
double cantilever_bending_fraction(int n) {
  // The n-th root is the one sign change in ((n - 1) pi, n pi): cos changes sign once there and
  // cosh > 1 makes |cos cosh| exceed 1 at both ends.
  double lo = (n - 1) * std::numbers::pi, hi = n * std::numbers::pi;
  const auto f = [](double b) { return 1.0 + std::cos(b) * std::cosh(b); };
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (f(lo) * f(mid) <= 0.0 ? hi : lo) = mid;
  }
  const double b = 0.5 * (lo + hi);  // beta L, with L = 1
  const double s = (std::cosh(b) + std::cos(b)) / (std::sinh(b) + std::sin(b));
  const auto phi = [b, s](double x) {
    return std::cosh(b * x) - std::cos(b * x) - s * (std::sinh(b * x) - std::sin(b * x));
  };
  // Simpson's rule, fine enough for 1e-10 here.
  const int steps = 20000;
  double integral = 0.0, square = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double w = (k == 0 || k == steps) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    const double v = phi(static_cast<double>(k) / steps);
    integral += w * v;
    square += w * v * v;
  }
  integral /= 3.0 * steps;
  square /= 3.0 * steps;
  return integral * integral / square;
}

// A slender clamped beam (120 x 3 voxels, nu = 0): the transverse effective mass of its first
// bending modes as Euler-Bernoulli gives it (61.3, 18.8, 6.5 %), and the axial one of its first
// extension mode as a clamped-free rod gives it (8 / pi^2 = 81.1 %).
TEST(ModalParticipation, ASlenderCantileverCarriesBeamTheorysShares) {
  const VoxelLayout layout({120, 3, 1}, 1e-3, MaterialIndex{1});
  const MaterialLibrary library = test::single_material(1e9, 0.0, 1000.0);
  ModalModel model(layout, library, {}, {}, ModalOptions{.mode_count = 8});
  const ModalResult modes = model.solve(layout);
  ASSERT_TRUE(modes.ok()) << modes.message;
  const ModalParticipation p = modal_participation(model, layout.materials(), modes);
  const Eigen::MatrixXd fractions = p.fractions();
  const Eigen::Index x = column(p, RigidMotion::kX), y = column(p, RigidMotion::kY);
  std::vector<double> bending, axial;
  for (Eigen::Index i = 0; i < fractions.rows(); ++i) {
    if (fractions(i, y) > 1e-4) bending.push_back(fractions(i, y));
    if (fractions(i, x) > 1e-4) axial.push_back(fractions(i, x));
    EXPECT_LT(std::min(fractions(i, x), fractions(i, y)), 1e-10) << "mode " << i + 1 << " is both axial and bending";
  }
  ASSERT_GE(bending.size(), 4u);
  ASSERT_GE(axial.size(), 1u);
  // Measured 0.16, 0.28, 0.38 and 0.59 % above theory: shares of the free mass (the clamped
  // nodes' is not in it, 0.17 % of the whole), and shear deformation and rotary inertia, which grow
  // with the mode number (L/h = 40).
  const double tolerance[] = {0.003, 0.005, 0.006, 0.01};
  for (int n = 1; n <= 4; ++n) {
    const double theory = cantilever_bending_fraction(n);
    EXPECT_NEAR(bending[static_cast<std::size_t>(n - 1)] / theory, 1.0, tolerance[n - 1])
        << "bending mode " << n << ": " << bending[static_cast<std::size_t>(n - 1)] << " against " << theory;
  }
  EXPECT_NEAR(cantilever_bending_fraction(1), 0.6131, 1e-4);  // the textbook figure
  EXPECT_NEAR(axial[0] / (8.0 / (std::numbers::pi * std::numbers::pi)), 1.0, 0.003);
}

// A blend's masses follow its density rule (linear in the fraction): a uniform half-way blend
// between the two materials has the mass of the mean density, and its effective masses are those
// of the modes solve(blend) returns.
TEST(ModalParticipation, ABlendWeighsTheMeanDensity) {
  const VoxelLayout layout({8, 3, 1}, 1e-3, MaterialIndex{1});
  const MaterialLibrary library = two_densities();
  ModalModel model(layout, library, {}, BoundaryConditions::free_free());
  const MaterialBlend blend = MaterialBlend::uniform(layout.size(), 1, 2, 0.5);
  const ModalResult modes = model.solve(blend);
  ASSERT_TRUE(modes.ok()) << modes.message;
  const ModalParticipation p = modal_participation(model, blend, modes);
  const double mean_density = 0.5 * (800.0 + 2500.0);
  EXPECT_NEAR(p.totals[column(p, RigidMotion::kX)] / (mean_density * 24 * 1e-9), 1.0, 1e-12);
  EXPECT_NEAR(p.effective_masses.col(column(p, RigidMotion::kY)).head(3).sum() / p.totals[column(p, RigidMotion::kY)],
              1.0, 1e-8);
}

TEST(ModalParticipation, RefusesModesOfAnotherModel) {
  const VoxelLayout small({4, 2, 1}, 1e-3, MaterialIndex{1}), large({6, 2, 1}, 1e-3, MaterialIndex{1});
  const MaterialLibrary library = two_densities();
  ModalModel a(small, library), b(large, library);
  const ModalResult modes = b.solve(large);
  ASSERT_TRUE(modes.ok());
  EXPECT_THROW(modal_participation(a, small.materials(), modes), std::invalid_argument);
  const ModalModel::Matrices matrices = a.assemble(small.materials());
  EXPECT_THROW(modal_participation(a.mesh(), matrices.mass, matrices.free_dof_of, Eigen::MatrixXd::Zero(3, 1)),
               std::invalid_argument);
}

}  // namespace
}  // namespace evovox::fem
